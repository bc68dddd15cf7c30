//! A sampled distance field: exact signed distances at the nodes of a regular grid, read back by
//! bilinear interpolation minus a slack that makes the answer a guaranteed lower bound.
//!
//! Why a lower bound: the true distance d is 1-Lipschitz, so at a point p inside a cell with corners
//! c_i and bilinear weights w_i, d(p) >= sum w_i (d(c_i) - |p - c_i|) >= bilinear(p) - h/sqrt(2).
//! The planner only ever proves safety with numbers that are never larger than the truth.
//! Values are capped at `cap` metres (the farthest distance any objective term looks at), which keeps
//! the build local to each obstacle and is still a lower bound of the capped distance.
//!
//! Drawn shapes (circles, rectangles, polygons) are few and large: each is splatted onto the nodes
//! near it, exactly. Sensed ones (grid cells, scan returns, points) are many and small: they go in
//! through one distance transform of the grid (`sensed_layer`), linear in the node count.

use super::edt::{distance_transform, sampled_transform};
use super::shape::Sensed;
use super::{Bounds, Obstacle, World};

/// Within this many nodes of a sensed obstacle the field holds exact distances; beyond, the
/// transform's bound, which gives away up to sqrt(2) h more. At the default spacing (a sixth of the
/// footprint radius) that is everywhere the footprint can touch, with two nodes to spare.
const EXACT_BAND: f64 = 8.0;

/// Where a field's nodes lie: node (i, j) at `min + (i h, j h)`, m, for i < nx, j < ny.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub min: [f64; 2],
    pub h: f64,
    pub nx: usize,
    pub ny: usize,
}

impl Grid {
    /// The nodes of spacing `h` from `domain`'s corner that cover it.
    fn over(domain: &Bounds, h: f64) -> Grid {
        let nx = ((domain.max[0] - domain.min[0]) / h).ceil() as usize + 1;
        let ny = ((domain.max[1] - domain.min[1]) / h).ceil() as usize + 1;
        Grid { min: domain.min, h, nx, ny }
    }
}

/// Index of the last node at or below coordinate `v` on an axis of `n` nodes from `lo`, spacing
/// `h`, clamped to the axis.
fn nearest_node_below(v: f64, lo: f64, h: f64, n: usize) -> usize {
    (((v - lo) / h).max(0.0) as usize).min(n - 1)
}

#[derive(Clone, Debug)]
pub struct ClearanceField {
    origin: [f64; 2],
    h: f64,
    inv_h: f64,
    nx: usize,
    ny: usize,
    /// The nodes' values, column by column (x major): shared between the fields of one map's
    /// drawn share and every sensed map laid on it, which differ only in `overlay`.
    values: std::sync::Arc<Vec<f32>>,
    /// Where sensed obstacles lowered a shared `values`: that window's own nodes.
    overlay: Option<Overlay>,
    slack: f64,
    cap: f64,
    /// Where the grid ends: outside it, bounds (if any) decide, else the obstacles' extent.
    bounds: Option<Bounds>,
    extent: Option<Bounds>,
    /// The world it was built from, where exact answers near contact need it (a vehicle's outline).
    world: Option<std::sync::Arc<World>>,
}

/// A window of a field's nodes, from node (i0, j0), `wx` x `wy` nodes, that hold their own values:
/// a sensed map's share on top of the drawn share's nodes, which it leaves as they are.
#[derive(Clone, Debug)]
struct Overlay {
    i0: usize,
    j0: usize,
    wx: usize,
    wy: usize,
    values: Vec<f32>,
}

impl Overlay {
    /// Is node (i, j) in the window?
    #[inline]
    fn holds(&self, i: usize, j: usize) -> bool {
        i.wrapping_sub(self.i0) < self.wx && j.wrapping_sub(self.j0) < self.wy
    }

    /// Writes the window's nodes into a field's `values`, `ny` nodes a column.
    fn write_into(&self, values: &mut [f32], ny: usize) {
        for (a, column) in self.values.chunks_exact(self.wy).enumerate() {
            let k = (self.i0 + a) * ny + self.j0;
            values[k..k + self.wy].copy_from_slice(column);
        }
    }
}

impl ClearanceField {
    /// Builds the field for `world` over its bounds, or over the obstacles' extent widened by `cap`
    /// when the map has no bounds (beyond that, the distance to the extent is the bound). The grid
    /// spacing is the finest from `h_min` metres up that keeps the node count under `max_nodes`.
    pub fn build(world: &World, cap: f64, h_min: f64, max_nodes: usize) -> Self {
        let grid = Self::layout(world, cap, h_min, max_nodes);
        Self::drawn(world, grid, cap).with_sensed(world, h_min, max_nodes).expect("laid out for this world")
    }

    /// Where [`build`](Self::build) puts the nodes of `world`'s field.
    pub fn layout(world: &World, cap: f64, h_min: f64, max_nodes: usize) -> Grid {
        let (domain, h, _) = Self::grid(world, cap, h_min, max_nodes);
        Grid::over(&domain, h)
    }

    /// The field of `world`'s bounds and drawn shapes on `grid`, its sensed obstacles left out: the
    /// share of a map that a new scan or costmap does not change.
    pub fn drawn(world: &World, grid: Grid, cap: f64) -> Self {
        let Grid { min, h, nx, ny } = grid;
        let mut values = vec![cap as f32; nx * ny];
        let node = |i: usize, j: usize| (min[0] + i as f64 * h, min[1] + j as f64 * h);
        if let Some(b) = &world.bounds {
            for (i, column) in values.chunks_exact_mut(ny).enumerate() {
                let x = node(i, 0).0;
                let across = (x - b.min[0]).min(b.max[0] - x);
                for (j, v) in column.iter_mut().enumerate() {
                    let y = node(i, j).1;
                    // Inside the box (every node but the far edge's, which may lie past it) the
                    // distance is the nearest side's; `inside_distance` handles the rest.
                    let along = (y - b.min[1]).min(b.max[1] - y);
                    let d = if across >= 0.0 && along >= 0.0 { across.min(along) } else { b.inside_distance(x, y) };
                    *v = d.min(cap) as f32;
                }
            }
        }
        // Splat each drawn obstacle onto the nodes within `cap` of its box (a distance is never
        // smaller than the box's, so no node farther away can change), column by column.
        let reach = cap + h;
        let index = |v: f64, lo: f64, n: usize| nearest_node_below(v, lo, h, n);
        for o in world.obstacles.iter().filter(|o| o.sensed().is_none()) {
            if let super::ObstacleShape::Polygon { vertices, holes } = &o.shape {
                let rings: Vec<&[[f64; 2]]> =
                    std::iter::once(vertices.as_slice()).chain(holes.iter().map(Vec::as_slice)).collect();
                super::rings::lower(&mut values, grid, &rings, reach);
                continue;
            }
            let b = o.aabb();
            let i0 = index(b.min[0] - reach - h, min[0], nx);
            let i1 = index(b.max[0] + reach + h, min[0], nx);
            for i in i0..=i1 {
                let x = node(i, 0).0;
                let across = (b.min[0] - x).max(x - b.max[0]).max(0.0);
                if across > reach {
                    continue;
                }
                let half = (reach * reach - across * across).sqrt();
                let j0 = index(b.min[1] - half - h, min[1], ny);
                let j1 = index(b.max[1] + half + h, min[1], ny);
                o.lower_column(x, (min[1], j0, h), &mut values[i * ny + j0..=i * ny + j1]);
            }
        }
        ClearanceField {
            origin: min,
            h,
            inv_h: 1.0 / h,
            nx,
            ny,
            values: std::sync::Arc::new(values),
            overlay: None,
            // The nodes' distances are stored in f32 (about 1e-5 m at the reach's magnitudes; the
            // geometry itself is f64); 1 mm covers it.
            slack: h * std::f64::consts::FRAC_1_SQRT_2 + 1e-3,
            cap,
            bounds: world.bounds,
            extent: world.extent().copied(),
            world: None,
        }
    }

    /// This field (of the drawn shapes, see [`drawn`](Self::drawn)) with `world`'s sensed obstacles
    /// added: the field [`build`](Self::build) gives for `world`, whose bounds and drawn shapes
    /// must be this field's. Only the nodes within the cap of a sensed obstacle are visited. None if
    /// `world` lays its nodes elsewhere (a new extent without bounds, another grid's lattice).
    pub fn with_sensed(mut self, world: &World, h_min: f64, max_nodes: usize) -> Option<Self> {
        let (domain, h, lattice) = Self::grid(world, self.cap, h_min, max_nodes);
        if Grid::over(&domain, h) != self.nodes() {
            return None;
        }
        let (nx, ny, cap) = (self.nx, self.ny, self.cap);
        self.flatten();
        if let Some(values) = std::sync::Arc::get_mut(&mut self.values) {
            sensed_layer(values, world, lattice, &domain, h, (nx, ny), cap);
        } else {
            // Shared with the drawn share's field (the map cache holds it): the sensed obstacles'
            // window gets nodes of its own, and the rest is not copied.
            self.overlay = sensed_reach(world, &domain, h, (nx, ny), cap)
                .map(|window| sensed_overlay(&self.values, window, world, lattice, &domain, h, ny, cap));
        }
        self.extent = world.extent().copied();
        Some(self)
    }

    /// Writes the overlay into the nodes (copying them if they are shared).
    fn flatten(&mut self) {
        if let Some(w) = self.overlay.take() {
            let ny = self.ny;
            w.write_into(std::sync::Arc::make_mut(&mut self.values).as_mut_slice(), ny);
        }
    }

    /// The value at node (i, j).
    #[inline]
    fn node(&self, i: usize, j: usize) -> f32 {
        match &self.overlay {
            Some(w) if w.holds(i, j) => w.values[(i - w.i0) * w.wy + (j - w.j0)],
            _ => self.values[i * self.ny + j],
        }
    }

    /// Where this field's nodes lie.
    pub fn nodes(&self) -> Grid {
        Grid { min: self.origin, h: self.h, nx: self.nx, ny: self.ny }
    }

    /// The field with the world it was built from kept beside it, for exact queries near contact.
    pub fn with_world(mut self, world: std::sync::Arc<World>) -> Self {
        self.world = Some(world);
        self
    }

    /// The world kept beside the field, if one is.
    pub fn world(&self) -> Option<&World> {
        self.world.as_deref()
    }

    /// The field's domain and spacing, and the grid whose lattice they lie on, if one does.
    fn grid(world: &World, cap: f64, h_min: f64, max_nodes: usize) -> (Bounds, f64, Option<&super::cells::Cells>) {
        let domain = match (&world.bounds, world.extent()) {
            (Some(b), _) => *b,
            (None, Some(e)) => e.expanded(cap),
            (None, None) => Bounds { min: [-1.0, -1.0], max: [1.0, 1.0] },
        };
        let h = super::grid_spacing(domain.max[0] - domain.min[0], domain.max[1] - domain.min[1], h_min, max_nodes);
        aligned(world, &domain, h, max_nodes).map_or((domain, h, None), |(c, d, h)| (d, h, Some(c)))
    }

    /// What [`build`](Self::build) would cost, in distance evaluations weighted by the obstacle's
    /// edge count: checked against a cap before building, so that a map of huge or intricate
    /// obstacles is refused rather than tying up a worker for minutes.
    pub fn build_cost(world: &World, cap: f64, h_min: f64, max_nodes: usize) -> f64 {
        let (domain, h, _) = Self::grid(world, cap, h_min, max_nodes);
        let nodes = ((domain.max[0] - domain.min[0]) / h + 1.0) * ((domain.max[1] - domain.min[1]) / h + 1.0);
        // Two transforms over every node and an exact look-up near the sensed obstacles.
        let sensed = if world.obstacles.iter().any(|o| o.sensed().is_some()) { 4.0 * nodes } else { 0.0 };
        sensed
            + world
                .obstacles
                .iter()
                .filter(|o| o.sensed().is_none())
                .map(|o| {
                    let a = o.aabb().expanded(cap + h);
                    let dx = (a.max[0].min(domain.max[0]) - a.min[0].max(domain.min[0])).max(0.0);
                    let dy = (a.max[1].min(domain.max[1]) - a.min[1].max(domain.min[1])).max(0.0);
                    let window = (dx / h + 1.0) * (dy / h + 1.0);
                    match &o.shape {
                        // `rings::lower`: each edge's pieces' boxes, a crossing per edge and column, the window once.
                        super::ObstacleShape::Polygon { vertices, holes } => {
                            let reach = cap + h;
                            let (mut along, mut edges) = (0.0, 0.0);
                            for (a, b) in std::iter::once(vertices).chain(holes).flat_map(|r| super::outline::edges(r))
                            {
                                let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                                let pieces = (len / reach).ceil().max(1.0);
                                along += pieces * ((len / pieces + 2.0 * reach) / h + 1.0).powi(2);
                                edges += 1.0;
                            }
                            along + (dx / h + 1.0) * edges + window
                        }
                        _ => window,
                    }
                })
                .sum::<f64>()
    }

    /// Memory held by the grid, bytes.
    /// What a lower bound gives away, m: the truth lies within twice this above it.
    pub fn slack(&self) -> f64 {
        self.slack
    }

    pub fn bytes(&self) -> usize {
        (self.values.len() + self.overlay.as_ref().map_or(0, |w| w.values.len())) * std::mem::size_of::<f32>()
    }

    /// A lower bound (m) of the signed distance from `(x, y)` to the nearest obstacle or bound.
    #[inline]
    pub fn lower_bound(&self, x: f64, y: f64) -> f64 {
        let gx = (x - self.origin[0]) * self.inv_h;
        let gy = (y - self.origin[1]) * self.inv_h;
        if gx >= 0.0 && gy >= 0.0 {
            let (i, j) = (gx as usize, gy as usize);
            if i + 1 < self.nx && j + 1 < self.ny {
                let (fx, fy) = (gx - i as f64, gy - j as f64);
                let [v00, v01, v10, v11] = self.cell(i, j).map(f64::from);
                let v0 = v00 + (v01 - v00) * fy;
                let v1 = v10 + (v11 - v10) * fy;
                return v0 + (v1 - v0) * fx - self.slack;
            }
        }
        self.outside(x, y)
    }

    /// The values at the corners of cell (i, j): nodes (i, j), (i, j + 1), (i + 1, j), (i + 1, j + 1).
    #[inline]
    fn cell(&self, i: usize, j: usize) -> [f32; 4] {
        let (values, k, stride) = match &self.overlay {
            None => (self.values.as_slice(), i * self.ny + j, self.ny),
            Some(w) if w.holds(i, j) && w.holds(i + 1, j + 1) => {
                (w.values.as_slice(), (i - w.i0) * w.wy + (j - w.j0), w.wy)
            }
            Some(w) if w.holds(i, j) || w.holds(i + 1, j + 1) || w.holds(i + 1, j) || w.holds(i, j + 1) => {
                return [self.node(i, j), self.node(i, j + 1), self.node(i + 1, j), self.node(i + 1, j + 1)];
            }
            Some(_) => (self.values.as_slice(), i * self.ny + j, self.ny),
        };
        let c = &values[k..k + stride + 2];
        [c[0], c[1], c[stride], c[stride + 1]]
    }

    #[cold]
    fn outside(&self, x: f64, y: f64) -> f64 {
        match (&self.bounds, &self.extent) {
            // Outside the fence (the grid covers exactly the bounds): exact.
            (Some(b), _) => b.inside_distance(x, y).min(self.cap),
            // No fence: every obstacle lies in the extent, and the grid covers it widened by `cap`.
            (None, Some(e)) => e.outside_distance(x, y).min(self.cap),
            (None, None) => self.cap,
        }
    }
}

/// The largest occupancy grid of `world` and the field's domain and spacing laid on its lattice: a
/// spacing `r / m` (m whole) no coarser than `h`, or where that would pass `max_nodes`, `m r` (less
/// than twice `h`), and the domain's corner moved down onto a cell corner. On the finer lattice
/// every cell corner is a node; on the coarser one every node is a cell corner. Either way the
/// nearest point of a cell's square to a node is a lattice point (the node clamped into the
/// square), so a distance transform of the lattice points on occupied squares gives exact
/// distances at the nodes, with no search. None if no grid is there, or its cells are too coarse
/// for either.
fn aligned<'a>(
    world: &'a World,
    domain: &Bounds,
    h: f64,
    max_nodes: usize,
) -> Option<(&'a super::cells::Cells, Bounds, f64)> {
    let cells = world
        .obstacles
        .iter()
        .filter_map(|o| match o.sensed() {
            Some(Sensed::Cells(c)) => Some(c),
            _ => None,
        })
        .max_by_key(|c| c.width * c.height)?;
    let r = cells.resolution;
    let fine = r / (r / h - 1e-9).ceil();
    let coarse = r * (h / r - 1e-9).ceil();
    [fine, coarse].into_iter().filter(|&s| s < 2.0 * h * (1.0 - 1e-9)).find_map(|h| {
        let snap = |lo: f64, o: f64| o + ((lo - o) / h).floor() * h;
        let d = Bounds {
            min: [snap(domain.min[0], cells.origin[0]), snap(domain.min[1], cells.origin[1])],
            max: domain.max,
        };
        let nodes = ((d.max[0] - d.min[0]) / h).ceil() * ((d.max[1] - d.min[1]) / h).ceil();
        (nodes <= max_nodes as f64).then_some((cells, d, h))
    })
}

/// The share of a grid whose cells are finer than the field's spacing (`h = m r`, m > 1): every
/// node is a corner of the cells' lattice, and [`sampled_transform`] gives exact distances at the
/// nodes while reading each cell once. A node on an occupied square (closed) is at 0 or inside,
/// where it takes minus its distance to the nearest lattice point on a free square or the grid's
/// edge (beyond which all is free).
fn coarse_layer(
    values: &mut [f32],
    cells: &super::cells::Cells,
    domain: &Bounds,
    h: f64,
    (nx, ny): (usize, usize),
    cap: f64,
) {
    let r = cells.resolution;
    let m = (h / r).round() as i64;
    let (w, hgt) = (cells.width, cells.height);
    let start = |lo: f64, o: f64| ((lo - o) / r).round() as i64;
    let qa: Vec<i64> = (0..nx as i64).map(|i| start(domain.min[0], cells.origin[0]) + m * i).collect();
    let qb: Vec<i64> = (0..ny as i64).map(|j| start(domain.min[1], cells.origin[1]) + m * j).collect();
    // The cells of rows b - 1 and b (those touching corner row b), combined by `join` cell by cell
    // (a row off the grid is all free), then a corner's two cells along the row the same way (the
    // cells off the grid's ends free too): the corner's four cells joined, 64 at a time.
    let mut band = vec![0u64; w.div_ceil(64)];
    let mut corners = |b: usize, join: fn(u64, u64) -> u64, row: &mut [u64]| {
        match (b.checked_sub(1).map(|j| cells.row_words(j)), (b < hgt).then(|| cells.row_words(b))) {
            (Some(l), Some(u)) => band.iter_mut().zip(l.iter().zip(u)).for_each(|(o, (&l, &u))| *o = join(l, u)),
            (Some(only), None) | (None, Some(only)) => band.iter_mut().zip(only).for_each(|(o, &c)| *o = join(c, 0)),
            (None, None) => band.fill(0),
        }
        // Corner a joins cells a - 1 and a: the band, and the band moved up one bit.
        for (k, out) in row.iter_mut().enumerate() {
            let at = band.get(k).copied().unwrap_or(0);
            let before = at << 1 | k.checked_sub(1).map_or(0, |k| band[k] >> 63);
            *out = join(at, before);
        }
    };
    // A corner is on an occupied square if one of its four cells is occupied.
    let to_occupied = sampled_transform((w + 1, hgt + 1), |b, row| corners(b, |l, u| l | u, row), &qa, &qb);
    let within = |q: i64, n: usize| q > 0 && q < n as i64;
    let occupied = |a: i64, b: i64| cells.is_occupied(a as usize, b as usize);
    let inside = |i: usize, j: usize| {
        let (a, b) = (qa[i], qb[j]);
        within(a, w)
            && within(b, hgt)
            && occupied(a - 1, b - 1)
            && occupied(a, b - 1)
            && occupied(a - 1, b)
            && occupied(a, b)
    };
    // Minus the depth at the nodes inside (on an occupied square, so at 0 from one): the distance
    // to the nearest lattice point on a free square (not all four of its cells occupied; the
    // grid's edge is). Inside a costmap's small blobs that point is a few corners away, so a
    // search in rings settles it; only the columns holding a node it cannot settle within
    // `RINGS` take the transform, which gives the same distance.
    const RINGS: i64 = 12;
    let inside = |i: usize, j: usize| to_occupied[i * ny + j] == 0.0 && inside(i, j);
    let free_corner = |a: i64, b: i64| {
        a <= 0
            || b <= 0
            || a >= w as i64
            || b >= hgt as i64
            || !(occupied(a - 1, b - 1) && occupied(a, b - 1) && occupied(a - 1, b) && occupied(a, b))
    };
    let on_lattice = |a: i64, b: i64| a >= 0 && b >= 0 && a <= w as i64 && b <= hgt as i64;
    // Squared depth (corners) of an inside node, if the rings settle it.
    let searched = |i: usize, j: usize| {
        let (a, b) = (qa[i], qb[j]);
        let mut best = i64::MAX;
        for k in 1..=RINGS {
            if k * k >= best {
                return Some(best);
            }
            for (c, d) in super::ring((a, b), k) {
                if on_lattice(c, d) && free_corner(c, d) {
                    best = best.min((c - a).pow(2) + (d - b).pow(2));
                }
            }
        }
        (best <= (RINGS + 1).pow(2)).then_some(best)
    };
    let mut unsettled = Vec::new();
    for (i, column) in values.chunks_exact_mut(ny).enumerate() {
        let mut settled = true;
        for (j, v) in column.iter_mut().enumerate() {
            let d = if inside(i, j) {
                let found = searched(i, j);
                settled &= found.is_some();
                // As the transform would give it (f32 corners), so that either way is the same.
                -(found.map_or(0.0, |sq| (sq as f64).sqrt() as f32 as f64)) * r
            } else {
                to_occupied[i * ny + j] as f64 * r
            };
            *v = v.min(d.min(cap) as f32);
        }
        if !settled {
            unsettled.push(i);
        }
    }
    if unsettled.is_empty() {
        return;
    }
    let columns: Vec<i64> = unsettled.iter().map(|&i| qa[i]).collect();
    // A corner is on a free square unless all four of its cells are occupied (off the grid is free).
    let far = sampled_transform(
        (w + 1, hgt + 1),
        |b, row| {
            corners(b, |l, u| l & u, row);
            row.iter_mut().for_each(|s| *s = !*s);
            // Only the lattice's w + 1 corners of the row: the bits past them stay clear.
            if (w + 1) % 64 != 0 {
                *row.last_mut().expect("a corner at least") &= (1u64 << ((w + 1) % 64)) - 1;
            }
        },
        &columns,
        &qb,
    );
    for (n, &i) in unsettled.iter().enumerate() {
        for j in (0..ny).filter(|&j| inside(i, j)) {
            let v = &mut values[i * ny + j];
            *v = v.min((-(far[n * ny + j] as f64) * r).min(cap) as f32);
        }
    }
}

/// The aligned grid's share of the field (see [`aligned`]): exact distances at every node, out of
/// two transforms. A node on a square (closed) of an occupied cell is at 0 or inside; one on no
/// square of a free cell (nor beyond the grid, where all is free) is inside, at minus its distance
/// to the nearest node that is.
fn aligned_layer(
    values: &mut [f32],
    cells: &super::cells::Cells,
    domain: &Bounds,
    h: f64,
    (nx, ny): (usize, usize),
    cap: f64,
) {
    let r = cells.resolution;
    // The cells whose closed squares hold a coordinate g (in cells): one, or two on a cell edge.
    let around = |g: f64| {
        let k = g.round();
        if (g - k).abs() < 1e-6 { (k - 1.0, k) } else { (g.floor(), g.floor()) }
    };
    let mut on_occupied = vec![false; nx * ny];
    let mut on_free = vec![false; nx * ny];
    for i in 0..nx {
        let (i0, i1) = around((domain.min[0] + i as f64 * h - cells.origin[0]) / r);
        for j in 0..ny {
            let (j0, j1) = around((domain.min[1] + j as f64 * h - cells.origin[1]) / r);
            let k = i * ny + j;
            for ci in [i0, i1] {
                for cj in [j0, j1] {
                    let inside = ci >= 0.0 && cj >= 0.0 && (ci as usize) < cells.width && (cj as usize) < cells.height;
                    if inside && cells.is_occupied(ci as usize, cj as usize) {
                        on_occupied[k] = true;
                    } else {
                        on_free[k] = true;
                    }
                }
            }
        }
    }
    let to_occupied = distance_transform(&on_occupied, nx, ny);
    let inside: Vec<bool> = on_free.iter().map(|f| !f).collect();
    let to_free = inside.iter().any(|&i| i).then(|| distance_transform(&on_free, nx, ny));
    for (k, v) in values.iter_mut().enumerate() {
        let d = match &to_free {
            Some(f) if inside[k] => -(f[k] as f64) * h,
            _ => to_occupied[k] as f64 * h,
        };
        *v = v.min(d.min(cap) as f32);
    }
}

/// The window of nodes within the cap (and two nodes) of the sensed obstacles, as node ranges
/// (i0, i1, j0, j1), inclusive: beyond it no value can drop. None without sensed obstacles.
fn sensed_reach(world: &World, domain: &Bounds, h: f64, (nx, ny): (usize, usize), cap: f64) -> Option<[usize; 4]> {
    let reach = world.obstacles.iter().filter(|o| o.sensed().is_some()).map(|o| o.aabb()).reduce(|a, b| a.union(&b))?;
    let reach = reach.expanded(cap + 2.0 * h);
    let index = |v: f64, lo: f64, n: usize| nearest_node_below(v, lo, h, n);
    let (i0, i1) = (index(reach.min[0], domain.min[0], nx), index(reach.max[0] + h, domain.min[0], nx));
    let (j0, j1) = (index(reach.min[1], domain.min[1], ny), index(reach.max[1] + h, domain.min[1], ny));
    Some([i0, i1, j0, j1])
}

/// The sensed obstacles' share of a field whose nodes are `values` (see [`sensed_window`]): the
/// window `[i0, i1, j0, j1]` ([`sensed_reach`]), with its nodes' new values.
#[allow(clippy::too_many_arguments)]
fn sensed_overlay(
    values: &[f32],
    [i0, i1, j0, j1]: [usize; 4],
    world: &World,
    lattice: Option<&super::cells::Cells>,
    domain: &Bounds,
    h: f64,
    ny: usize,
    cap: f64,
) -> Overlay {
    let (wx, wy) = (i1 - i0 + 1, j1 - j0 + 1);
    let mut window: Vec<f32> = (i0..=i1).flat_map(|i| values[i * ny + j0..=i * ny + j1].iter().copied()).collect();
    let min = [domain.min[0] + i0 as f64 * h, domain.min[1] + j0 as f64 * h];
    let local = Bounds { min, max: [min[0] + (wx - 1) as f64 * h, min[1] + (wy - 1) as f64 * h] };
    sensed_window(&mut window, world, lattice, &local, h, (wx, wy), cap);
    Overlay { i0, j0, wx, wy, values: window }
}

/// Adds the sensed obstacles to `values` (see [`sensed_window`]), visiting only the window of
/// nodes within the cap (and two nodes) of them: beyond it no value can drop.
fn sensed_layer(
    values: &mut [f32],
    world: &World,
    lattice: Option<&super::cells::Cells>,
    domain: &Bounds,
    h: f64,
    (nx, ny): (usize, usize),
    cap: f64,
) {
    match sensed_reach(world, domain, h, (nx, ny), cap) {
        None => {}
        Some(whole) if whole == [0, nx - 1, 0, ny - 1] => {
            sensed_window(values, world, lattice, domain, h, (nx, ny), cap)
        }
        Some(window) => sensed_overlay(values, window, world, lattice, domain, h, ny, cap).write_into(values, ny),
    }
}

/// Adds the sensed obstacles to `values`: the grid the field lies on (`lattice`) exactly, by
/// [`aligned_layer`]; every other one as follows. Every node whose square (of side `h`, centred on it)
/// meets a sensed obstacle is a seed, so every obstacle point is within h/sqrt(2) of a seed and a
/// node at transform distance d is at least d - h/sqrt(2) clear. Nodes inside grid cells take minus
/// their distance to the nearest node outside every cell (a free point, so no nearer than the
/// depth). Within `EXACT_BAND` nodes, either way, the exact distance replaces the bound.
fn sensed_window(
    values: &mut [f32],
    world: &World,
    lattice: Option<&super::cells::Cells>,
    domain: &Bounds,
    h: f64,
    (nx, ny): (usize, usize),
    cap: f64,
) {
    // The grid the field lies on takes the exact transform; the rest the bound and the band.
    match lattice {
        Some(cells) if h > 1.5 * cells.resolution => coarse_layer(values, cells, domain, h, (nx, ny), cap),
        Some(cells) => aligned_layer(values, cells, domain, h, (nx, ny), cap),
        None => {}
    }
    let sensed: Vec<&Obstacle> = world
        .obstacles
        .iter()
        .filter(|o| match o.sensed() {
            Some(Sensed::Cells(c)) => !lattice.is_some_and(|l| std::ptr::eq(l, c)),
            Some(Sensed::Points(_)) => true,
            None => false,
        })
        .collect();
    if sensed.is_empty() {
        return;
    }
    let mut seed = vec![false; nx * ny];
    let mut inside = vec![false; nx * ny];
    // Node index range whose coordinate lies in [lo, hi] along an axis starting at `o` with `n` nodes.
    let span = |lo: f64, hi: f64, o: f64, n: usize| {
        let a = ((lo - o) / h - 1e-9).ceil().max(0.0) as usize;
        let b = ((hi - o) / h + 1e-9).floor();
        (a, if b < 0.0 { None } else { Some((b as usize).min(n - 1)) })
    };
    for o in &sensed {
        match o.sensed().expect("filtered") {
            Sensed::Points(points) => {
                for p in points.iter() {
                    let (i, j) = (((p[0] - domain.min[0]) / h).round(), ((p[1] - domain.min[1]) / h).round());
                    if i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < ny {
                        seed[i as usize * ny + j as usize] = true;
                    }
                }
            }
            Sensed::Cells(cells) => {
                let r = cells.resolution;
                for (ci, cj) in cells.occupied() {
                    let [x0, y0] = cells.corner(ci, cj);
                    let ((a0, Some(a1)), (b0, Some(b1))) = (
                        span(x0 - h / 2.0, x0 + r + h / 2.0, domain.min[0], nx),
                        span(y0 - h / 2.0, y0 + r + h / 2.0, domain.min[1], ny),
                    ) else {
                        continue;
                    };
                    let ((i0, i1), (j0, j1)) =
                        (span(x0, x0 + r, domain.min[0], nx), span(y0, y0 + r, domain.min[1], ny));
                    for a in a0..=a1 {
                        for b in b0..=b1 {
                            seed[a * ny + b] = true;
                            inside[a * ny + b] |=
                                a >= i0 && i1.is_some_and(|i1| a <= i1) && b >= j0 && j1.is_some_and(|j1| b <= j1);
                        }
                    }
                }
            }
        }
    }
    let to_obstacle = distance_transform(&seed, nx, ny);
    let to_free =
        inside.iter().any(|&i| i).then(|| distance_transform(&inside.iter().map(|i| !i).collect::<Vec<_>>(), nx, ny));
    let band = EXACT_BAND * h;
    // Points are many and each is a query's whole answer, so their exact distances come from a splat
    // instead of a search per node: far enough that a node within the band finds its nearest point
    // (no farther than its seed node's transform distance and h/sqrt 2), the same squared distances
    // a search takes the least of.
    let (points, others): (Vec<&Obstacle>, Vec<&Obstacle>) =
        sensed.iter().partition(|o| matches!(o.sensed(), Some(Sensed::Points(_))));
    let near = (!points.is_empty())
        .then(|| squared_to_points(&points, domain, h, (nx, ny), band + h * std::f64::consts::FRAC_1_SQRT_2 + h));
    let exact = |k: usize| {
        let (x, y) = (domain.min[0] + (k / ny) as f64 * h, domain.min[1] + (k % ny) as f64 * h);
        let to_points = near.as_ref().map_or(f64::INFINITY, |n| n[k].sqrt());
        super::nearest(others.iter().copied(), x, y, to_points)
    };
    for (k, v) in values.iter_mut().enumerate() {
        let bound = if inside[k] {
            let d = to_free.as_ref().map_or(f64::INFINITY, |f| f[k] as f64 * h);
            if d <= band || d.is_infinite() { exact(k) } else { -d }
        } else {
            let d = to_obstacle[k] as f64 * h;
            if d - h * std::f64::consts::FRAC_1_SQRT_2 >= cap {
                continue;
            }
            if d <= band { exact(k) } else { d - h * std::f64::consts::FRAC_1_SQRT_2 }
        };
        *v = v.min(bound.min(cap) as f32);
    }
}

/// Squared distance (m^2) from each node of the `nx` x `ny` grid on `domain` to the nearest of the
/// `points` obstacles' points within `reach` m of it; infinite where none is. A column at a time
/// over each point's disc, in a loop the compiler vectorises.
fn squared_to_points(points: &[&Obstacle], domain: &Bounds, h: f64, (nx, ny): (usize, usize), reach: f64) -> Vec<f64> {
    let mut near = vec![f64::INFINITY; nx * ny];
    let index = |v: f64, lo: f64, n: usize| nearest_node_below(v, lo, h, n);
    for p in points.iter().filter_map(|o| match o.sensed() {
        Some(Sensed::Points(p)) => Some(p),
        _ => None,
    }) {
        for &[px, py] in p.iter() {
            let (i0, i1) = (index(px - reach, domain.min[0], nx), index(px + reach + h, domain.min[0], nx));
            for i in i0..=i1 {
                let dx = domain.min[0] + i as f64 * h - px;
                if dx.abs() > reach {
                    continue;
                }
                let half = (reach * reach - dx * dx).sqrt();
                let (j0, j1) = (index(py - half, domain.min[1], ny), index(py + half + h, domain.min[1], ny));
                for (j, v) in near[i * ny + j0..=i * ny + j1].iter_mut().enumerate() {
                    let dy = domain.min[1] + (j0 + j) as f64 * h - py;
                    *v = v.min(dx * dx + dy * dy);
                }
            }
        }
    }
    near
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Obstacle, ObstacleShape};

    #[test]
    fn field_never_exceeds_the_exact_distance_and_stays_close_to_it() {
        let obstacles = vec![
            Obstacle::new(ObstacleShape::Circle { center: [10.0, 5.0], radius: 3.0 }).unwrap(),
            Obstacle::new(ObstacleShape::Rectangle { center: [-8.0, 0.0], size: [6.0, 2.0], rotation: 0.7 }).unwrap(),
            Obstacle::new(ObstacleShape::Polygon {
                holes: Vec::new(),
                vertices: vec![[0.0, -20.0], [6.0, -20.0], [6.0, -10.0], [3.0, -14.0], [0.0, -10.0]],
            })
            .unwrap(),
        ];
        let world = World::new(obstacles, Some(Bounds { min: [-30.0, -30.0], max: [30.0, 30.0] }));
        let field = ClearanceField::build(&world, 10.0, 0.25, 1_000_000);
        let mut worst: f64 = 0.0;
        for k in 0..20_000 {
            // A cheap deterministic scatter over (and a little beyond) the map.
            let x = -32.0 + 64.0 * ((k as f64 * 0.618_033_988_75) % 1.0);
            let y = -32.0 + 64.0 * ((k as f64 * 0.414_213_562_37) % 1.0);
            let exact = world.distance(x, y).min(10.0);
            let lb = field.lower_bound(x, y);
            assert!(lb <= exact + 1e-9, "at ({x}, {y}) field {lb} > exact {exact}");
            worst = worst.max(exact - lb);
        }
        // The slack is h/sqrt(2) = 0.177 m; interpolation error adds a little near corners.
        assert!(worst < 0.5, "field too pessimistic: {worst}");
    }

    /// A scan in one corner of a large fenced map changes the drawn field only near it (within the
    /// cap and the transform's h/sqrt 2 of give), and the
    /// result is the whole build's: a lower bound, exact at the nodes near the returns.
    #[test]
    fn sensed_obstacles_change_the_drawn_field_only_within_the_cap() {
        let bounds = Some(Bounds { min: [-100.0, -100.0], max: [100.0, 100.0] });
        let circle = Obstacle::new(ObstacleShape::Circle { center: [30.0, 30.0], radius: 4.0 }).unwrap();
        let points = Obstacle::new(ObstacleShape::Points {
            points: (0..300).map(|k| [-80.0 + (k as f64 * 0.3).cos() * 6.0, -70.0 + k as f64 * 0.04]).collect(),
        })
        .unwrap();
        let drawn_world = World::new(vec![circle.clone()], bounds);
        let world = World::new(vec![circle, points], bounds);
        let (cap, h) = (10.0, 0.25);
        let grid = ClearanceField::layout(&world, cap, h, 1_000_000);
        let drawn = ClearanceField::drawn(&drawn_world, grid, cap);
        let field = drawn.clone().with_sensed(&world, h, 1_000_000).expect("the same nodes");
        assert_eq!(field.nodes(), ClearanceField::build(&world, cap, h, 1_000_000).nodes());
        let (mut changed, mut far_changed) = (0, 0);
        let nodes = |f: &ClearanceField| (0..f.nx * f.ny).map(|k| f.node(k / f.ny, k % f.ny)).collect::<Vec<_>>();
        for (k, (a, b)) in nodes(&field).iter().zip(&nodes(&drawn)).enumerate() {
            let (x, y) = (grid.min[0] + (k / grid.ny) as f64 * h, grid.min[1] + (k % grid.ny) as f64 * h);
            if a != b {
                changed += 1;
                far_changed += usize::from(world.obstacles[1].signed_distance(x, y) > cap + h);
            }
            let exact = world.distance(x, y).min(cap);
            assert!(*a as f64 <= exact + 1e-4, "node ({x}, {y}) holds {a} > {exact}");
            if world.obstacles[1].signed_distance(x, y) < 0.5 {
                assert!((*a as f64 - exact).abs() < 1e-4, "node ({x}, {y}) near the returns: {a} vs {exact}");
            }
        }
        assert!(changed > 1000 && far_changed == 0, "{changed} nodes changed, {far_changed} beyond the cap");
        // The drawn field shared (as the map cache shares it), the sensed share lies in a window of
        // its own; it reads as the field built whole does, bit for bit, wherever it is asked.
        let whole = ClearanceField::build(&world, cap, h, 1_000_000);
        assert!(field.overlay.is_some() && whole.overlay.is_none());
        assert!(field.bytes() < drawn.bytes() + drawn.bytes() / 10, "the window is a corner's");
        for k in 0..200_000 {
            let (x, y) = (-101.0 + (k % 449) as f64 * 0.4507, -101.0 + (k / 449) as f64 * 0.4501);
            assert_eq!(field.lower_bound(x, y).to_bits(), whole.lower_bound(x, y).to_bits(), "at ({x}, {y})");
        }
        // Another fence lays the nodes elsewhere: no layering onto this field.
        let moved = World::new(world.obstacles.clone(), Some(Bounds { min: [-90.0, -100.0], max: [100.0, 100.0] }));
        assert!(drawn.with_sensed(&moved, h, 1_000_000).is_none());
    }

    /// Sensed obstacles through the distance transform: never above the exact distance anywhere,
    /// and as close to it as the drawn shapes' splat within the exact band.
    #[test]
    fn a_sensed_field_is_a_lower_bound_and_exact_near_the_obstacles() {
        use crate::world::GridData;
        let (w, hgt) = (40, 30);
        let data: Vec<i8> =
            (0..w * hgt).map(|k| if (k * 37) % 23 < 2 || (300..330).contains(&k) { 100 } else { 0 }).collect();
        let obstacles = vec![
            Obstacle::new(ObstacleShape::OccupancyGrid {
                origin: [-10.0, -5.0],
                resolution: 0.3,
                width: w,
                height: hgt,
                data: GridData(data),
                occupied_threshold: 65,
                unknown: Default::default(),
            })
            .unwrap(),
            Obstacle::new(ObstacleShape::Points {
                points: (0..200).map(|k| [8.0 + (k as f64 * 0.1).sin() * 5.0, 10.0 + k as f64 * 0.05]).collect(),
            })
            .unwrap(),
            Obstacle::new(ObstacleShape::Circle { center: [12.0, -8.0], radius: 2.0 }).unwrap(),
            // A second grid, off the first one's lattice: through the bound and the band.
            Obstacle::new(ObstacleShape::OccupancyGrid {
                origin: [-17.03, 10.01],
                resolution: 0.23,
                width: 12,
                height: 9,
                data: GridData((0..108).map(|k| if k % 5 < 2 { 100 } else { 0 }).collect()),
                occupied_threshold: 65,
                unknown: Default::default(),
            })
            .unwrap(),
        ];
        let world = World::new(obstacles, Some(Bounds { min: [-20.0, -20.0], max: [20.0, 25.0] }));
        let (domain, spacing, lattice) = ClearanceField::grid(&world, 10.0, 0.1, 1_000_000);
        assert!(
            lattice.is_some_and(|c| c.resolution == 0.3) && (spacing - 0.1).abs() < 1e-12,
            "the field lies on the larger grid"
        );
        assert!(((domain.min[0] + 10.0) / 0.1 - ((domain.min[0] + 10.0) / 0.1).round()).abs() < 1e-6);
        let h = 0.1;
        let field = ClearanceField::build(&world, 10.0, h, 1_000_000);
        let mut worst_near: f64 = 0.0;
        for k in 0..40_000 {
            let x = -21.0 + 42.0 * ((k as f64 * 0.618_033_988_75) % 1.0);
            let y = -21.0 + 47.0 * ((k as f64 * 0.414_213_562_37) % 1.0);
            let exact = world.distance(x, y).min(10.0);
            let lb = field.lower_bound(x, y);
            assert!(lb <= exact + 1e-9, "at ({x}, {y}) field {lb} > exact {exact}");
            if exact.abs() < 5.0 * h {
                worst_near = worst_near.max(exact - lb);
            }
        }
        // At the nodes near the obstacles the field holds the exact distance (the lattice's grid by
        // the transform, the rest through the band).
        for i in (0..400).step_by(7) {
            for j in (0..450).step_by(5) {
                let (x, y) = (domain.min[0] + i as f64 * spacing, domain.min[1] + j as f64 * spacing);
                let exact = world.distance(x, y);
                if exact.abs() < 0.5 {
                    let node = field.lower_bound(x, y) + field.slack();
                    assert!((node - exact).abs() < 1e-4, "node ({x}, {y}) holds {node}, the exact distance is {exact}");
                }
            }
        }
        // Within the band only the interpolation's slack and its error remain (as for drawn shapes).
        assert!(worst_near < 2.0 * field.slack(), "near the obstacles the field gives away {worst_near} m");
    }

    /// A costmap finer than the field (0.05 m cells, nodes every third corner): the nodes hold the
    /// exact signed distance everywhere, inside the blocks too (a small one, whose depths the ring
    /// search settles, and a large one, whose deep columns take the transform), and the field
    /// stays a lower bound.
    #[test]
    fn a_field_coarser_than_its_grid_is_exact_at_the_nodes() {
        use crate::world::GridData;
        let (w, hgt) = (170, 130);
        let data: Vec<i8> = (0..w * hgt)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                let block = (30..100).contains(&i) && (20..80).contains(&j)
                    || (120..140).contains(&i) && (90..105).contains(&j);
                if block || (k * 37) % 211 < 3 || (i + j) % 97 == 0 { 100 } else { 0 }
            })
            .collect();
        let grid = Obstacle::new(ObstacleShape::OccupancyGrid {
            origin: [-3.02, 1.01],
            resolution: 0.05,
            width: w,
            height: hgt,
            data: GridData(data),
            occupied_threshold: 65,
            unknown: Default::default(),
        })
        .unwrap();
        let world = World::new(vec![grid], Some(Bounds { min: [-4.0, 0.0], max: [6.0, 8.5] }));
        // 20,000 nodes: too few for the cells' own lattice (34,000), so every third corner.
        let (cap, h_min, max_nodes) = (2.0, 0.12, 20_000);
        let (domain, h, lattice) = ClearanceField::grid(&world, cap, h_min, max_nodes);
        assert!(lattice.is_some() && (h - 0.15).abs() < 1e-12, "nodes every third corner, not {h}");
        let field = ClearanceField::build(&world, cap, h_min, max_nodes);
        let (mut inside, mut checked) = (0, 0);
        for i in 0..field.nx {
            for j in 0..field.ny {
                let (x, y) = (domain.min[0] + i as f64 * h, domain.min[1] + j as f64 * h);
                let exact = world.distance(x, y).min(cap);
                let node = field.node(i, j) as f64;
                assert!((node - exact).abs() < 1e-4, "node ({x}, {y}) holds {node}, exact {exact}");
                inside += usize::from(exact < 0.0);
                checked += 1;
            }
        }
        assert!(inside > 50 && checked > 3000, "{inside} of {checked} nodes inside");
        for k in 0..20_000 {
            let x = -4.5 + 11.0 * ((k as f64 * 0.618_033_988_75) % 1.0);
            let y = -0.5 + 9.5 * ((k as f64 * 0.414_213_562_37) % 1.0);
            let exact = world.distance(x, y).min(cap);
            assert!(field.lower_bound(x, y) <= exact + 1e-9, "at ({x}, {y})");
        }
    }
}
