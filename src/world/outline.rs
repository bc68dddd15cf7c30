//! A vehicle's outline: a simple polygon (convex or not) in the body frame, placed at a pose, and
//! its exact distance to the obstacles of a [`World`]. Body frame: x forward, y starboard, metres;
//! placed at heading h (clockwise from north) its vertex (bx, by) lies at
//! (x + bx cos h - by sin h, y + bx sin h + by cos h) in the world's (north, east) frame.
//!
//! Two simple shapes that do not overlap are apart by the shortest distance between their edges;
//! they overlap when an edge crosses an edge or one holds a vertex of the other. Each obstacle kind
//! is reduced to those two tests (a circle to its centre, a grid to its occupied squares, points to
//! themselves), so the answer is exact, not sampled.

use super::shape::Obstacle;
use super::{Bounds, World};

/// Outlines of up to this many vertices are placed without an allocation.
const STACK_VERTICES: usize = 64;

/// A polygon in the body frame and the radius of the disc about the body origin that holds it. On
/// the wire it is the list of vertices, `[[x, y], ...]`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(from = "Vec<[f64; 2]>", into = "Vec<[f64; 2]>")]
pub struct Outline {
    body: Vec<[f64; 2]>,
    reach: f64,
    inner: f64,
    /// Two discs (body-frame centre, radius) whose union holds the outline: its two halves across
    /// its longer side, each in the disc about its box's centre through its farthest point.
    cover: [([f64; 2], f64); 2],
}

impl From<Vec<[f64; 2]>> for Outline {
    fn from(body: Vec<[f64; 2]>) -> Self {
        Outline::new(body)
    }
}

impl From<Outline> for Vec<[f64; 2]> {
    fn from(o: Outline) -> Self {
        o.body
    }
}

impl Outline {
    /// `body`: the vertices in order (either sense), at least three, not self-intersecting.
    pub fn new(body: Vec<[f64; 2]>) -> Self {
        let reach = body.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
        let inner = if body.len() >= 3 { point_distance(&body, [0.0, 0.0]).abs() } else { 0.0 };
        let cover = halves_cover(&body);
        Outline { body, reach, inner, cover }
    }

    /// A lower bound (m) of the outline's distance to what `field` bounds, placed at `(x, y,
    /// heading)`: the nearest of its two covering discs by the field's lower bound at their centres.
    pub fn cover_clearance(&self, field: &super::ClearanceField, x: f64, y: f64, heading: f64) -> f64 {
        let (s, c) = heading.sin_cos();
        self.cover
            .iter()
            .map(|([bx, by], r)| field.lower_bound(x + bx * c - by * s, y + bx * s + by * c) - r)
            .fold(f64::INFINITY, f64::min)
    }

    /// The vertices, body frame.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.body
    }

    /// Distance (m) from the body origin to the nearest edge: the disc of this radius lies inside
    /// the outline when the origin does.
    pub fn inner(&self) -> f64 {
        self.inner
    }

    /// Radius (m) of the smallest disc about the body origin that holds the outline: no point of it
    /// moves farther than `reach * angle` when the vehicle turns by `angle` radians on the spot.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The largest distance (m) of a vertex from the body's x axis: half the lane the outline sweeps
    /// flying straight ahead.
    pub fn half_width(&self) -> f64 {
        self.body.iter().map(|v| v[1].abs()).fold(0.0, f64::max)
    }

    /// The vertices placed at `(x, y)` with `heading` (rad), into `out` (world frame).
    pub fn place(&self, x: f64, y: f64, heading: f64, out: &mut Vec<[f64; 2]>) {
        out.clear();
        out.resize(self.body.len(), [0.0; 2]);
        self.place_into(x, y, heading, out);
    }

    /// [`place`](Self::place) into a slice of the outline's length.
    fn place_into(&self, x: f64, y: f64, heading: f64, out: &mut [[f64; 2]]) {
        let (s, c) = heading.sin_cos();
        for (o, [bx, by]) in out.iter_mut().zip(&self.body) {
            *o = [x + bx * c - by * s, y + bx * s + by * c];
        }
    }
}

/// Two discs that hold a polygon (body frame) between them: it is cut across its longer side at
/// its box's middle, and each half lies in the disc about the half's box centre through the
/// farthest of its points. The farthest point of a polygon's part within a slab is one of its
/// vertices in the slab or a crossing of an edge with the slab's sides, so those are all it reads.
fn halves_cover(body: &[[f64; 2]]) -> [([f64; 2], f64); 2] {
    let Some(Bounds { min: lo, max: hi }) = Bounds::around(body) else { return [([0.0; 2], 0.0); 2] };
    // Along axis `a` (0: x, 1: y), cut at the middle.
    let a = if hi[0] - lo[0] >= hi[1] - lo[1] { 0 } else { 1 };
    let mid = 0.5 * (lo[a] + hi[a]);
    let half = |from: f64, to: f64| -> ([f64; 2], f64) {
        let mut points: Vec<[f64; 2]> = body.iter().copied().filter(|p| (from..=to).contains(&p[a])).collect();
        for (p, q) in edges(body) {
            for cut in [from, to] {
                if (p[a] - cut) * (q[a] - cut) < 0.0 {
                    let t = (cut - p[a]) / (q[a] - p[a]);
                    points.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
                }
            }
        }
        let Bounds { min: plo, max: phi } =
            Bounds::around(&points).expect("a slab of the box holds a vertex or a crossing");
        let centre = [0.5 * (plo[0] + phi[0]), 0.5 * (plo[1] + phi[1])];
        let r = points.iter().map(|p| (p[0] - centre[0]).hypot(p[1] - centre[1])).fold(0.0, f64::max);
        // A hair more, so that rounding never leaves a vertex outside.
        (centre, r * (1.0 + 1e-12) + 1e-12)
    };
    [half(lo[a], mid), half(mid, hi[a])]
}

impl World {
    /// Distance (m) from the outline placed at `(x, y, heading)` to the nearest obstacle or bound:
    /// exact, 0 where they touch or overlap; `cap` where that is all it can be (nothing nearer than
    /// `cap` is looked for).
    pub fn outline_distance(&self, outline: &Outline, x: f64, y: f64, heading: f64, cap: f64) -> f64 {
        // The rollouts ask this at every step near contact: the placed vertices stay on the stack
        // for any outline the wire accepts (64 vertices at most).
        let n = outline.body.len();
        if n <= STACK_VERTICES {
            let mut placed = [[0.0; 2]; STACK_VERTICES];
            outline.place_into(x, y, heading, &mut placed[..n]);
            self.polygon_distance(&placed[..n], cap)
        } else {
            let mut placed = Vec::new();
            outline.place(x, y, heading, &mut placed);
            self.polygon_distance(&placed, cap)
        }
    }

    /// The outline's clearance (m) at `(x, y, heading)`, 0 in contact: exact while it is under the
    /// outline's reach, beyond that the centre's distance less the reach (a lower bound, within the
    /// outline's room, reach - inner, of the truth). The outline must hold its origin.
    pub fn outline_clearance(&self, outline: &Outline, x: f64, y: f64, heading: f64) -> f64 {
        let centre = self.distance(x, y);
        let far = centre - outline.reach();
        if far >= outline.reach() {
            return far;
        }
        // The disc of radius `inner` about the origin lies inside the outline: the outline is no
        // farther than `centre - inner` from the nearest obstacle, so nothing beyond it is looked at.
        self.outline_distance(outline, x, y, heading, centre - outline.inner() + 1e-9)
    }

    /// [`outline_distance`](Self::outline_distance) for a polygon already in the world frame.
    pub fn polygon_distance(&self, poly: &[[f64; 2]], cap: f64) -> f64 {
        let aabb = Bounds::around(poly).expect("an outline has vertices");
        let mut best = cap;
        if let Some(b) = &self.bounds {
            // The bounds' inside is convex: the polygon leaves it first at a vertex.
            for p in poly {
                best = best.min(b.inside_distance(p[0], p[1]).max(0.0));
            }
        }
        for o in &self.obstacles {
            if best <= 0.0 {
                break;
            }
            if boxes_apart(&aabb, &o.aabb()) < best {
                best = best.min(obstacle_distance(o, poly, &aabb, best));
            }
        }
        best.max(0.0)
    }
}

/// Distance from `poly` (world frame, box `aabb`) to one obstacle, or `best` if that is nearer.
fn obstacle_distance(o: &Obstacle, poly: &[[f64; 2]], aabb: &Bounds, best: f64) -> f64 {
    use super::shape::Sensed;
    if let Some((c, r)) = o.circle() {
        return best.min(point_distance(poly, c) - r);
    }
    match o.sensed() {
        Some(Sensed::Cells(cells)) => {
            let h = cells.resolution;
            // Each square gets a lower bound: every point of the polygon lies within `rho` of its
            // box's centre, so a square is no nearer than its distance from there less `rho`; a
            // convex polygon (the usual rectangle) bounds it tighter, as a point is at least as far
            // from it as from the farthest of its edges' lines, and a square's points lie within
            // its half-diagonal of its centre. The squares are then measured nearest first, and
            // the first whose bound passes the best so far ends the search: among a costmap's
            // cells only the few at the front are measured edge to edge.
            let c = [(aabb.min[0] + aabb.max[0]) / 2.0, (aabb.min[1] + aabb.max[1]) / 2.0];
            let rho = poly.iter().map(|p| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).fold(0.0, f64::max).sqrt();
            let mut lines = [([0.0; 2], [0.0; 2]); STACK_VERTICES];
            let sides = convex_sides(poly, &mut lines);
            let lines = &lines[..sides];
            let half_diagonal = h * std::f64::consts::FRAC_1_SQRT_2;
            NEAR.with_borrow_mut(|near| {
                near.clear();
                cells.each_occupied_within(&aabb.expanded(best), |i, j| {
                    let [x0, y0] = cells.corner(i, j);
                    let q = [x0 + h / 2.0, y0 + h / 2.0];
                    let mut across = f64::NEG_INFINITY;
                    for (a, n) in lines {
                        across = across.max(n[0] * (q[0] - a[0]) + n[1] * (q[1] - a[1]));
                    }
                    // The lines' bound first: it turns most squares away without a square root.
                    if across - half_diagonal >= best {
                        return;
                    }
                    let round = Bounds { min: [x0, y0], max: [x0 + h, y0 + h] }.outside_distance(c[0], c[1]) - rho;
                    let bound = round.max(across - half_diagonal);
                    if bound < best {
                        near.push((bound, [x0, y0]));
                    }
                });
                // Nearest bound first, picked one at a time: the search nearly always ends after
                // a few squares, so sorting them all would cost more than it saves.
                let mut best = best;
                while best > 0.0 {
                    let Some(k) = (0..near.len()).min_by(|&a, &b| near[a].0.total_cmp(&near[b].0)) else { break };
                    let (bound, [x0, y0]) = near.swap_remove(k);
                    if bound >= best {
                        break;
                    }
                    let square = Bounds { min: [x0, y0], max: [x0 + h, y0 + h] };
                    let d = if sides > 0 {
                        convex_square_distance(poly, lines, aabb, &square)
                    } else {
                        polygons_distance(poly, &[[x0, y0], [x0 + h, y0], [x0 + h, y0 + h], [x0, y0 + h]])
                    };
                    best = best.min(d);
                }
                best
            })
        }
        Some(Sensed::Points(points)) => {
            let mut best = best;
            for p in points.within(&aabb.expanded(best)) {
                best = best.min(point_distance(poly, *p));
            }
            best
        }
        None => {
            let outer = o.outline().expect("a drawn obstacle that is not a circle has an outline");
            best.min(if o.holes().is_empty() {
                polygons_distance(poly, &outer)
            } else {
                region_distance(poly, &outer, o.holes())
            })
        }
    }
}

thread_local! {
    /// The squares a costmap query is still to measure, with their bounds: reused, since the
    /// rollouts ask at every step near contact.
    static NEAR: std::cell::RefCell<Vec<(f64, [f64; 2])>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Distance between a convex polygon (its edges' `lines` from [`convex_sides`], box `aabb`) and an
/// axis-aligned `square`, 0 if they touch or overlap. Two convex shapes are apart exactly when a
/// side of one has all of the other beyond it (the separating axis theorem: here the polygon's
/// edges' normals and the square's axes); apart, the nearest pair has a vertex of one at one end,
/// and a vertex's distance to a box takes no edge loop.
fn convex_square_distance(poly: &[[f64; 2]], lines: &[([f64; 2], [f64; 2])], aabb: &Bounds, square: &Bounds) -> f64 {
    let h = square.max[0] - square.min[0];
    let centre = [square.min[0] + h / 2.0, square.min[1] + h / 2.0];
    let apart = boxes_apart(aabb, square) > 0.0
        || lines.iter().any(|(a, n)| {
            // The square's nearest point along the normal: its centre less its half-width's reach.
            n[0] * (centre[0] - a[0]) + n[1] * (centre[1] - a[1]) - 0.5 * h * (n[0].abs() + n[1].abs()) > 0.0
        });
    if !apart {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for p in poly {
        let dx = (square.min[0] - p[0]).max(p[0] - square.max[0]).max(0.0);
        let dy = (square.min[1] - p[1]).max(p[1] - square.max[1]).max(0.0);
        best = best.min(dx * dx + dy * dy);
    }
    let corners = [square.min, [square.max[0], square.min[1]], square.max, [square.min[0], square.max[1]]];
    best.min(vertices_to_edges_squared(&corners, poly)).sqrt()
}

/// For a convex `poly` with at most `STACK_VERTICES` vertices, each edge's start and outward unit
/// normal written into `lines`, and their count; 0 (no lines, no bound) otherwise.
fn convex_sides(poly: &[[f64; 2]], lines: &mut [([f64; 2], [f64; 2]); STACK_VERTICES]) -> usize {
    if poly.len() > STACK_VERTICES {
        return 0;
    }
    let n = poly.len();
    let turn = |k: usize| orient(poly[k], poly[(k + 1) % n], poly[(k + 2) % n]);
    let (left, right) = (0..n).fold((false, false), |(l, r), k| (l || turn(k) > 0.0, r || turn(k) < 0.0));
    if left == right {
        return 0;
    }
    // Turning left at every vertex, the inside is on the left of each edge.
    let side = if left { 1.0 } else { -1.0 };
    for (k, (a, b)) in edges(poly).enumerate() {
        let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
        let len = (ux * ux + uy * uy).sqrt();
        if len == 0.0 {
            return 0;
        }
        lines[k] = (a, [side * uy / len, -side * ux / len]);
    }
    n
}

/// Gap (m) between two boxes along the axis where they are farthest apart; 0 if they overlap. A
/// lower bound of the distance between anything inside them.
fn boxes_apart(a: &Bounds, b: &Bounds) -> f64 {
    let dx = (b.min[0] - a.max[0]).max(a.min[0] - b.max[0]).max(0.0);
    let dy = (b.min[1] - a.max[1]).max(a.min[1] - b.max[1]).max(0.0);
    dx.hypot(dy)
}

/// Signed distance from point `p` to the polygon: negative inside.
pub fn point_distance(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let d = edges(poly).map(|(a, b)| point_segment_squared(p, a, b)).fold(f64::INFINITY, f64::min).sqrt();
    if contains(poly, p) { -d } else { d }
}

/// Distance between two simple polygons, 0 if they touch or overlap.
pub fn polygons_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    if contains(b, a[0]) || contains(a, b[0]) {
        return 0.0;
    }
    if edges(a).any(|(p, q)| edges(b).any(|(r, s)| cross(p, q, r, s))) {
        return 0.0;
    }
    // Apart, the nearest pair has a vertex of one polygon at one end: the nearest of the vertices'
    // distances to the other's edges. Squared until the end, one square root per pair of polygons
    // (libm's hypot per vertex and edge was most of a rectangle's plan among a costmap's cells).
    vertices_to_edges_squared(a, b).min(vertices_to_edges_squared(b, a)).sqrt()
}

/// Distance from simple polygon `a` to the region inside `outer` and outside every one of `holes`
/// (a zone with holes, or the cover around a fence), 0 if they touch or overlap. As for two
/// polygons: apart, the nearest pair has a vertex at one end, on whichever ring.
pub fn region_distance(a: &[[f64; 2]], outer: &[[f64; 2]], holes: &[Vec<[f64; 2]>]) -> f64 {
    let rings = || std::iter::once(outer).chain(holes.iter().map(Vec::as_slice));
    let in_region = contains(outer, a[0]) && !holes.iter().any(|h| contains(h, a[0]));
    if in_region || rings().any(|r| contains(a, r[0])) {
        return 0.0;
    }
    if rings().any(|r| edges(a).any(|(p, q)| edges(r).any(|(u, v)| cross(p, q, u, v)))) {
        return 0.0;
    }
    rings()
        .map(|r| vertices_to_edges_squared(a, r).min(vertices_to_edges_squared(r, a)))
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// The smallest squared distance from a vertex of `a` to an edge of `b`.
fn vertices_to_edges_squared(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let mut best = f64::INFINITY;
    for &v in a {
        for (r, s) in edges(b) {
            best = best.min(point_segment_squared(v, r, s));
        }
    }
    best
}

pub(crate) fn edges(poly: &[[f64; 2]]) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
    poly.iter().zip(poly.iter().cycle().skip(1)).map(|(a, b)| (*a, *b))
}

/// Is `p` inside the polygon (even-odd rule; a point on an edge may go either way, and then the
/// edge distance, 0, decides)?
pub fn contains(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    for (a, b) in edges(poly) {
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Squared distance from `p` to the segment ab.
pub(crate) fn point_segment_squared(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = ux * ux + uy * uy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (dx, dy) = (a[0] + t * ux - p[0], a[1] + t * uy - p[1]);
    dx * dx + dy * dy
}

/// Which side of the line a -> b point c is on (twice the signed area of the triangle): positive
/// to the left, as x then y are laid out.
pub fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Do segments pq and rs cross properly (each one's ends strictly on either side of the other)?
fn cross(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let (d1, d2) = (orient(p, q, r), orient(p, q, s));
    let (d3, d4) = (orient(r, s, p), orient(r, s, q));
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{GridData, ObstacleShape, Unknown};

    fn rect_robot() -> Outline {
        Outline::new(vec![[0.254, 0.215], [0.254, -0.215], [-0.254, -0.215], [-0.254, 0.215]])
    }

    /// Brute force: the smallest distance between points sampled densely on the outline's edges and
    /// the world's exact point distance (an upper bound that converges on the truth).
    fn sampled(world: &World, placed: &[[f64; 2]]) -> f64 {
        let mut best = f64::INFINITY;
        for (a, b) in edges(placed) {
            for k in 0..=400 {
                let t = k as f64 / 400.0;
                best = best.min(world.distance(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])));
            }
        }
        best.max(0.0)
    }

    #[test]
    fn placing_turns_clockwise_like_heading() {
        let mut out = Vec::new();
        // Facing east, the nose (x forward) points east and the starboard side south.
        Outline::new(vec![[1.0, 0.0], [0.0, 0.5], [0.0, -0.5]]).place(
            10.0,
            20.0,
            std::f64::consts::FRAC_PI_2,
            &mut out,
        );
        for (got, want) in out.iter().zip([[10.0, 21.0], [9.5, 20.0], [10.5, 20.0]]) {
            assert!((got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn every_obstacle_kind_agrees_with_dense_sampling() {
        let grid: Vec<i8> = (0..100).map(|k| if k % 7 == 0 { 100 } else { 0 }).collect();
        let world = World::new(
            vec![
                Obstacle::new(ObstacleShape::Circle { center: [2.0, 0.0], radius: 0.5 }).unwrap(),
                Obstacle::new(ObstacleShape::Rectangle { center: [-2.0, 1.0], size: [1.0, 0.4], rotation: 0.6 })
                    .unwrap(),
                Obstacle::new(ObstacleShape::Polygon {
                    holes: Vec::new(),
                    vertices: vec![[0.0, 3.0], [1.0, 3.0], [1.0, 4.0], [0.5, 3.3], [0.0, 4.0]],
                })
                .unwrap(),
                Obstacle::new(ObstacleShape::Points { points: vec![[-1.0, -2.0], [0.3, -1.7]] }).unwrap(),
                Obstacle::new(ObstacleShape::OccupancyGrid {
                    origin: [3.0, 3.0],
                    resolution: 0.2,
                    width: 10,
                    height: 10,
                    data: GridData(grid),
                    occupied_threshold: 65,
                    unknown: Unknown::Free,
                })
                .unwrap(),
            ],
            Some(Bounds { min: [-6.0, -6.0], max: [8.0, 8.0] }),
        );
        let robot = rect_robot();
        let mut placed = Vec::new();
        for (x, y) in
            [(0.0, 0.0), (1.2, 0.1), (-1.4, 0.8), (0.5, 2.6), (-0.6, -1.5), (2.9, 3.2), (5.0, 5.0), (-5.6, 0.0)]
        {
            for k in 0..16 {
                let h = k as f64 * 0.4;
                robot.place(x, y, h, &mut placed);
                let exact = world.polygon_distance(&placed, 10.0);
                let dense = sampled(&world, &placed);
                // Dense sampling overestimates by at most half a sample spacing's sagitta; an overlap
                // with no edge point inside an obstacle (a point inside the robot) reads 0 exactly.
                assert!(exact <= dense + 1e-9, "({x}, {y}, {h}): exact {exact} above sampled {dense}");
                assert!(dense - exact < 2e-3 || exact == 0.0, "({x}, {y}, {h}): exact {exact}, sampled {dense}");
            }
        }
    }

    #[test]
    fn a_gap_a_few_centimetres_wider_than_the_robot_is_open_its_circle_is_not() {
        // Two walls 0.47 m apart along x: the 0.43 m wide robot fits lengthwise, its 0.333 m disc does not.
        let wall = |y: f64| {
            Obstacle::new(ObstacleShape::Rectangle { center: [0.0, y], size: [4.0, 1.0], rotation: 0.0 }).unwrap()
        };
        let world = World::new(vec![wall(0.735), wall(-0.735)], None);
        let robot = rect_robot();
        let along = world.outline_distance(&robot, 0.0, 0.0, 0.0, 1.0);
        assert!((along - 0.02).abs() < 1e-9, "{along}");
        assert!(world.distance(0.0, 0.0) < robot.reach(), "the circumscribed disc touches");
        assert_eq!(
            world.outline_distance(&robot, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 1.0),
            0.0,
            "across, it does not fit"
        );
    }

    /// The distance between two polygons, against the smallest distance between their edges
    /// sampled densely: apart at many offsets and turns (concave included), and 0 for a thin bar
    /// laid across a square with no vertex of either inside the other.
    #[test]
    fn polygons_apart_or_crossing_agree_with_their_sampled_edges() {
        let square = [[0.0, 0.0], [0.05, 0.0], [0.05, 0.05], [0.0, 0.05]];
        assert_eq!(polygons_distance(&[[-1.0, 0.02], [1.0, 0.02], [1.0, 0.03], [-1.0, 0.03]], &square), 0.0);
        let notch = [[0.0, 0.0], [0.6, 0.0], [0.6, 0.5], [0.3, 0.15], [0.0, 0.5]];
        let sample = |poly: &[[f64; 2]]| -> Vec<[f64; 2]> {
            edges(poly)
                .flat_map(|(a, b)| {
                    (0..200).map(move |k| {
                        let t = k as f64 / 200.0;
                        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
                    })
                })
                .collect()
        };
        let mut apart = 0;
        for k in 0..60 {
            let (angle, dx, dy) = (k as f64 * 0.37, 0.2 + 0.013 * k as f64, -0.3 + 0.011 * k as f64);
            let (c, s) = (angle.cos(), angle.sin());
            let moved: Vec<[f64; 2]> = square
                .iter()
                .map(|p| [0.2 + dx + 3.0 * (c * p[0] - s * p[1]), 0.6 + dy + 3.0 * (s * p[0] + c * p[1])])
                .collect();
            let d = polygons_distance(&notch, &moved);
            if d == 0.0 {
                continue;
            }
            let (a, b) = (sample(&notch), sample(&moved));
            let sampled = a
                .iter()
                .flat_map(|p| b.iter().map(move |q| (p[0] - q[0]).hypot(p[1] - q[1])))
                .fold(f64::INFINITY, f64::min);
            assert!(d <= sampled + 1e-12 && sampled - d < 0.01, "offset {k}: {d} against sampled {sampled}");
            apart += 1;
        }
        assert!(apart >= 20, "only {apart} of the 60 placements apart");
    }

    proptest::proptest! {
        /// The convex shortcut (separating axes, then vertices to a box) is the general polygon
        /// distance, for a rotated convex outline against a square anywhere near it, apart,
        /// touching or overlapping.
        #[test]
        fn a_convex_outline_and_a_square_measure_as_two_polygons(
            x in -0.8f64..0.8, y in -0.8f64..0.8, heading in -3.2f64..3.2, side in 0.01f64..0.3,
            skew in 0.0f64..0.2,
        ) {
            let outline = Outline::new(vec![[0.3 + skew, 0.0], [0.1, -0.2], [-0.25, -0.15], [-0.25, 0.2], [0.1, 0.22]]);
            let mut placed = Vec::new();
            outline.place(0.0, 0.0, heading, &mut placed);
            let mut lines = [([0.0; 2], [0.0; 2]); STACK_VERTICES];
            let sides = convex_sides(&placed, &mut lines);
            proptest::prop_assert_eq!(sides, placed.len());
            let aabb = Bounds::around(&placed).unwrap();
            let square = Bounds { min: [x, y], max: [x + side, y + side] };
            let fast = convex_square_distance(&placed, &lines[..sides], &aabb, &square);
            let general = polygons_distance(&placed, &[[x, y], [x + side, y], [x + side, y + side], [x, y + side]]);
            proptest::prop_assert!((fast - general).abs() < 1e-12, "fast {} general {}", fast, general);
        }
    }

    /// Every point of an outline, convex or not, long or wide, lies in one of its two covering
    /// discs, and each disc is smaller than the reach's.
    #[test]
    fn two_discs_hold_the_outline() {
        let notch = vec![[0.6, -0.3], [0.6, 0.3], [-0.1, 0.3], [0.2, 0.0], [-0.1, -0.3], [-0.4, -0.3], [-0.4, 0.25]];
        let wide = vec![[0.1, -0.5], [0.1, 0.5], [-0.1, 0.5], [-0.1, -0.5]];
        for body in [rect_robot().vertices().to_vec(), notch, wide] {
            let o = Outline::new(body.clone());
            assert!(o.cover.iter().all(|(_, r)| *r < o.reach()), "{:?}", o.cover);
            let inside = |p: [f64; 2]| o.cover.iter().any(|(c, r)| (p[0] - c[0]).hypot(p[1] - c[1]) <= *r);
            for (a, b) in edges(&body) {
                for k in 0..=200 {
                    let t = k as f64 / 200.0;
                    let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                    assert!(inside(p), "{p:?} of {body:?} outside {:?}", o.cover);
                }
            }
            for i in 0..=40 {
                for j in 0..=40 {
                    let p = [-0.6 + 1.2 * i as f64 / 40.0, -0.6 + 1.2 * j as f64 / 40.0];
                    assert!(!contains(&body, p) || inside(p), "{p:?} of {body:?} outside {:?}", o.cover);
                }
            }
        }
    }

    #[test]
    fn an_obstacle_inside_the_outline_is_contact() {
        let world = World::new(vec![Obstacle::new(ObstacleShape::Points { points: vec![[0.1, 0.05]] }).unwrap()], None);
        assert_eq!(world.outline_distance(&rect_robot(), 0.0, 0.0, 0.3, 1.0), 0.0);
    }

    /// Against the brute force over every occupied square: the bounds that skip squares and the
    /// nearest-first order never change the answer, for the BARN rectangle anywhere on a random
    /// costmap, at any cap.
    #[test]
    fn a_costmaps_distance_is_its_nearest_squares_measured_one_by_one() {
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (w, hgt, res) = (90usize, 80usize, 0.05);
        let data: Vec<i8> = (0..w * hgt).map(|_| if rnd() < 0.2 { 100 } else { 0 }).collect();
        let shape = ObstacleShape::OccupancyGrid {
            origin: [-2.0, -1.5],
            resolution: res,
            width: w,
            height: hgt,
            data: GridData(data.clone()),
            occupied_threshold: 65,
            unknown: Unknown::Free,
        };
        let world = World::new(vec![Obstacle::new(shape).unwrap()], None);
        let robot = rect_robot();
        let mut placed = Vec::new();
        for _ in 0..1000 {
            let (x, y, h, cap) = (-2.5 + 5.5 * rnd(), -2.0 + 5.0 * rnd(), 7.0 * rnd(), 0.4 * rnd());
            robot.place(x, y, h, &mut placed);
            let got = world.polygon_distance(&placed, cap);
            let mut want = cap;
            for j in 0..hgt {
                for i in 0..w {
                    if data[j * w + i] == 100 {
                        let (x0, y0) = (-2.0 + i as f64 * res, -1.5 + j as f64 * res);
                        want = want.min(polygons_distance(
                            &placed,
                            &[[x0, y0], [x0 + res, y0], [x0 + res, y0 + res], [x0, y0 + res]],
                        ));
                    }
                }
            }
            assert!((got - want.max(0.0)).abs() < 1e-9, "({x}, {y}, {h}) cap {cap}: got {got} want {want}");
        }
    }
}
