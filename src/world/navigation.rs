//! A navigation function: the length of the shortest path to the goal that keeps the footprint
//! clear, on a grid, by Dijkstra over 8-connected nodes (Brock and Khatib's global DWA uses one in
//! place of the heading-to-target term; the paper names it as the way out of local minima).
//! Built once per (map, goal, footprint) and shared.

use super::{Bounds, ClearanceField};

/// Values are metres of path, weighted near obstacles (see `build`).
pub struct CostToGo {
    origin: [f64; 2],
    h: f64,
    nx: usize,
    ny: usize,
    /// Metres to the goal; infinite where the goal cannot be reached.
    values: Vec<f32>,
    /// At nodes outside every obstacle that no free path reaches (too close to an obstacle for the
    /// footprint, or in a pocket whose mouths the grid shows shut): the metres to the goal by the
    /// way back to free space, that way counted `WAY_BACK` times (read only where a cell has no
    /// reached free corner).
    back: Vec<f32>,
    /// Footprint clearance at each node, m: the field's value there less the footprint radius.
    room: Vec<f32>,
    /// Distance (m) from the goal to the nearest obstacle or bound: the room a vehicle has to come
    /// to rest in once it is there (infinite unless given, see `with_goal_clearance`).
    pub goal_clearance: f64,
}

/// How many times a metre counts on the way back to free space from a node the footprint does not
/// fit at (`CostToGo::build`).
const WAY_BACK: f32 = 3.0;

/// Room (m) by which a step on the way back may seem to narrow and still count as widening: the
/// field's rounding, not a squeeze.
const WIDENING_TOL: f32 = 1e-3;

/// The 8-connected grid's steps, (di, dj), axis-aligned first.
const NEIGHBOURS: [(i64, i64); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)];

/// The 8-connected steps from node `k` of an `nx` x `ny` grid: each neighbour and whether the step
/// is diagonal. A diagonal step must not cut the corner between two nodes that `open` refuses.
fn steps(k: usize, (nx, ny): (usize, usize), open: impl Fn(usize) -> bool) -> impl Iterator<Item = (usize, bool)> {
    let (i, j) = ((k / ny) as i64, (k % ny) as i64);
    NEIGHBOURS.into_iter().filter_map(move |(di, dj)| {
        let (ni, nj) = (i + di, j + dj);
        if ni < 0 || nj < 0 || ni >= nx as i64 || nj >= ny as i64 {
            return None;
        }
        let diagonal = di != 0 && dj != 0;
        if diagonal && !(open(i as usize * ny + nj as usize) || open(ni as usize * ny + j as usize)) {
            return None;
        }
        Some((ni as usize * ny + nj as usize, diagonal))
    })
}

/// Dijkstra from the `seeds` (nodes whose `values` are set) over the 8-connected `passable` nodes
/// of an `nx` x `ny` grid of spacing `h`; a step between nodes k and n costs its length times
/// `weight(k, n)`, which lies in `[least, heaviest]` (or is infinite: no step).
///
/// The queue is Dial's: buckets of width `least h / 2`, half the cheapest step. A node taken from
/// the lowest bucket is final, as a heap's minimum would be, since whatever could still improve it
/// lies a whole step lower, in a bucket already emptied; so the values are Dijkstra's, at a
/// bucket's cost instead of a heap's. The buckets form a ring that spans the dearest step; the
/// seeds, sorted, join it as it reaches them. Should a weight leave its range, or rounding put
/// a node below the bucket being emptied, it goes in the nearest bucket still to come, and the
/// search corrects labels instead, still exact.
fn spread(
    values: &mut [f32],
    seeds: Vec<usize>,
    passable: &[bool],
    (nx, ny): (usize, usize),
    h: f64,
    (least, heaviest): (f32, f32),
    weight: impl Fn(usize, usize) -> f32,
) {
    let diagonal = (h * std::f64::consts::SQRT_2) as f32;
    let width = 0.5 * least as f64 * h;
    let bucket = |d: f32| (d as f64 / width) as u64;
    let span = (std::f64::consts::SQRT_2 * heaviest as f64 / (0.5 * least as f64)).ceil() as u64 + 2;
    let mut ring: Vec<Vec<(f32, u32)>> = vec![Vec::new(); span as usize];
    let mut seeds: Vec<(f32, u32)> = seeds.into_iter().map(|k| (values[k], k as u32)).collect();
    seeds.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut next_seed, mut queued) = (0, 0usize);
    let Some(&(first, _)) = seeds.first() else { return };
    let mut current = bucket(first);
    loop {
        while next_seed < seeds.len() && bucket(seeds[next_seed].0) < current + span {
            let (d, k) = seeds[next_seed];
            ring[(bucket(d).max(current) % span) as usize].push((d, k));
            (next_seed, queued) = (next_seed + 1, queued + 1);
        }
        let slot = (current % span) as usize;
        let Some((d, k)) = ring[slot].pop() else {
            if queued == 0 {
                let Some(&(d, _)) = seeds.get(next_seed) else { break };
                current = bucket(d);
            } else {
                current += 1;
            }
            continue;
        };
        queued -= 1;
        let k = k as usize;
        if d > values[k] {
            continue;
        }
        for (n, slanted) in steps(k, (nx, ny), |m| passable[m]) {
            if !passable[n] {
                continue;
            }
            let nd = d + if slanted { diagonal } else { h as f32 } * weight(k, n);
            if nd < values[n] {
                values[n] = nd;
                let b = bucket(nd).clamp(current, current + span - 1);
                ring[(b % span) as usize].push((nd, n as u32));
                queued += 1;
            }
        }
    }
}

/// The way back (`back`, metres counted `WAY_BACK` times) for the nodes outside every obstacle that
/// neither a free path nor the widening way back reaches: out through the widest mouth, the nearest
/// among mouths equally wide. Widths are compared in steps of `step` m (the field's slack, below
/// which they cannot be told apart): level by level from the footprint fitting (room 0) down to
/// touching (room -`clear`), the spread admits the stranded nodes with at least that much room, seeded
/// only from nodes whose own way out is at least that wide. A node narrower than the level that borders
/// what the level reached takes its way out from there (its own squeeze is where it already is).
fn ways_out_of_pockets(
    back: &mut [f32],
    values: &[f32],
    room: &[f32],
    clear: f32,
    step: f32,
    (nx, ny): (usize, usize),
    h: f64,
) {
    let outside = |k: usize| room[k] + clear > 0.0;
    // The narrowest room on each node's way out: free space is as wide as can be, the widening
    // way back is as wide as where it starts, the rest is not known yet.
    let mut width: Vec<f32> = (0..nx * ny)
        .map(|k| {
            if values[k].is_finite() {
                f32::INFINITY
            } else if back[k].is_finite() {
                room[k]
            } else {
                f32::NEG_INFINITY
            }
        })
        .collect();
    // A diagonal step must not cut the corner between two nodes inside obstacles.
    let neighbours = |k: usize| {
        steps(k, (nx, ny), outside).map(move |(n, slanted)| (n, if slanted { std::f64::consts::SQRT_2 } else { 1.0 }))
    };
    let mut stranded: Vec<usize> = (0..nx * ny).filter(|&k| outside(k) && width[k] == f32::NEG_INFINITY).collect();
    let mut passable = vec![false; nx * ny];
    let mut level = 0.0_f32;
    while level + clear > 0.0 && !stranded.is_empty() {
        for &k in &stranded {
            passable[k] = room[k] >= level;
        }
        let mut open = Vec::new();
        for &k in stranded.iter().filter(|&&k| passable[k]) {
            for (n, _) in neighbours(k) {
                if width[n] >= level {
                    back[n] = values[n].min(back[n]);
                    open.push(n);
                }
            }
        }
        spread(back, open, &passable, (nx, ny), h, (WAY_BACK, WAY_BACK), |_, _| WAY_BACK);
        for &k in &stranded {
            if passable[k] && back[k].is_finite() {
                width[k] = level;
            }
            passable[k] = false;
        }
        // The fringe: one step onto what is now known, no further this level.
        let fringe: Vec<(usize, f32)> = stranded
            .iter()
            .filter(|&&k| back[k].is_infinite())
            .filter_map(|&k| {
                neighbours(k)
                    .filter(|&(n, _)| width[n] >= level)
                    .map(|(n, stride)| values[n].min(back[n]) + (stride * h) as f32 * WAY_BACK)
                    .min_by(f32::total_cmp)
                    .map(|d| (k, d))
            })
            .collect();
        for (k, d) in fringe {
            back[k] = d;
            width[k] = room[k];
        }
        stranded.retain(|&k| back[k].is_infinite());
        level -= step.max(1e-3);
    }
}

impl CostToGo {
    /// Over `domain` at spacing `h` (widened to keep under `max_nodes`), nodes whose clearance lower
    /// bound exceeds `clear` are free. The goal's own node is the source even if it is not free.
    /// Within `margin` metres of the footprint touching, a step costs up to twice its length
    /// (quadratically in how far inside the margin it is), so that the shortest path keeps clear of
    /// walls and corners where the map leaves room, as a pilot would: the path hugging every corner
    /// is the one a vehicle that cannot pivot cannot follow.
    pub fn build(
        field: &ClearanceField,
        domain: &Bounds,
        goal: [f64; 2],
        clear: f64,
        margin: f64,
        h: f64,
        max_nodes: usize,
    ) -> Self {
        let (w, hgt) = (domain.max[0] - domain.min[0], domain.max[1] - domain.min[1]);
        let h = super::grid_spacing(w, hgt, h, max_nodes);
        let (nx, ny) = ((w / h).ceil() as usize + 1, (hgt / h).ceil() as usize + 1);
        let node = |k: usize| (domain.min[0] + (k / ny) as f64 * h, domain.min[1] + (k % ny) as f64 * h);
        let room: Vec<f32> = (0..nx * ny)
            .map(|k| {
                let (x, y) = node(k);
                (field.lower_bound(x, y) - clear) as f32
            })
            .collect();
        let free: Vec<bool> = room.iter().map(|&c| c > 0.0).collect();
        // At a node the field is exact (its slack covers what lies between nodes).
        let exact_room: Vec<f32> = room.iter().map(|&c| c + field.slack() as f32).collect();
        let weight = |k: usize| {
            let inside = if margin > 0.0 { (1.0 - room[k] / margin as f32).max(0.0) } else { 0.0 };
            1.0 + inside * inside
        };
        let mut values = vec![f32::INFINITY; nx * ny];
        let gi = (((goal[0] - domain.min[0]) / h).round().max(0.0) as usize).min(nx - 1);
        let gj = (((goal[1] - domain.min[1]) / h).round().max(0.0) as usize).min(ny - 1);
        let g = gi * ny + gj;
        let (gx, gy) = node(g);
        values[g] = ((gx - goal[0]).hypot(gy - goal[1])) as f32;
        // Steps cost one to two times their length (the goal's own node aside, which may be inside
        // the margin's far side: `spread` copes).
        spread(&mut values, vec![g], &free, (nx, ny), h, (1.0, 2.0), |k, n| 0.5 * (weight(k) + weight(n)));
        // The way back, for nodes too close to an obstacle for the footprint yet outside every
        // obstacle: a vehicle can stand there, at the braking check's edge (pressed against a wall,
        // or wedged where a pocket narrows below its width), and from there every term that reads
        // the cost-to-go must still point out. Each metre back to free space counts WAY_BACK
        // times, so the way out is the nearest one unless a farther one saves that much.
        let near: Vec<bool> = room.iter().map(|&c| c <= 0.0 && c + clear as f32 > 0.0).collect();
        let mut back = vec![f32::INFINITY; nx * ny];
        let mut open = Vec::new();
        // Every way back starts at a reached free node next to a near one.
        for k in 0..nx * ny {
            let (i, j) = (k / ny, k % ny);
            let borders = || {
                (i.saturating_sub(1)..(i + 2).min(nx))
                    .any(|a| (j.saturating_sub(1)..(j + 2).min(ny)).any(|b| near[a * ny + b]))
            };
            if free[k] && values[k].is_finite() && borders() {
                back[k] = values[k];
                open.push(k);
            }
        }
        // The seeds keep their own values in `back`: `at` reads `back` only in a cell with no
        // reached free corner, so they are never read there.
        // Spread from free space inward, a step may not lead to more room: followed back out, the
        // way then widens at every step. Without that it could lead on through a squeeze narrower
        // than where the vehicle stands (a holonomic vehicle wedged between two trees was pointed
        // deeper in and stalled, seed 11 forest map 7).
        spread(&mut back, open, &near, (nx, ny), h, (WAY_BACK, WAY_BACK), |k, n| {
            if room[n] > room[k] + WIDENING_TOL { f32::INFINITY } else { WAY_BACK }
        });
        // What that leaves out, outside every obstacle: pockets whose only mouths the grid rounds
        // shut (free nodes no free path reaches) and the squeezes beyond a mouth's narrowest point.
        // A vehicle can still drift in (the medium vehicle on seed 21's S-passage map 3 slid in
        // through a 1.96 m gap its grid shows closed, then knew no way out and pressed on toward
        // the target through a gap narrower than its footprint). From there the way out is through
        // the widest mouth, the nearest among equals.
        ways_out_of_pockets(&mut back, &values, &room, clear as f32, field.slack() as f32, (nx, ny), h);
        CostToGo { origin: domain.min, h, nx, ny, values, back, room: exact_room, goal_clearance: f64::INFINITY }
    }

    /// The same, knowing how far the goal is from the nearest obstacle or bound (m).
    pub fn with_goal_clearance(mut self, clearance: f64) -> Self {
        self.goal_clearance = clearance;
        self
    }

    /// Metres to the goal from `(x, y)`: bilinear over the reachable corners of its cell, or where it
    /// has none over its corners' ways back (infinite if the point is off the grid or has neither).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        self.blend(&self.values, x, y).or_else(|| self.blend(&self.back, x, y)).unwrap_or(f64::INFINITY)
    }

    /// [`at`](Self::at) where the point's cell has a corner on a footprint-clear path to the goal,
    /// `None` elsewhere (no path, or only a way back).
    pub fn on_path(&self, x: f64, y: f64) -> Option<f64> {
        self.blend(&self.values, x, y)
    }

    /// Bilinear over the corners of `(x, y)`'s cell where `values` is finite.
    fn blend(&self, values: &[f32], x: f64, y: f64) -> Option<f64> {
        let (k, fx, fy) = self.cell(x, y)?;
        let corners = [
            (k, (1.0 - fx) * (1.0 - fy)),
            (k + 1, (1.0 - fx) * fy),
            (k + self.ny, fx * (1.0 - fy)),
            (k + self.ny + 1, fx * fy),
        ];
        let (mut sum, mut weight) = (0.0, 0.0);
        for (n, w) in corners {
            if values[n].is_finite() {
                sum += values[n] as f64 * w;
                weight += w;
            }
        }
        (weight > 1e-9).then(|| sum / weight)
    }

    /// The node at the lower corner of `(x, y)`'s cell and the point's fractions across the cell;
    /// `None` off the grid (a point must have all four corners on it).
    fn cell(&self, x: f64, y: f64) -> Option<(usize, f64, f64)> {
        let (gx, gy) = ((x - self.origin[0]) / self.h, (y - self.origin[1]) / self.h);
        if gx < 0.0 || gy < 0.0 {
            return None;
        }
        let (i, j) = (gx as usize, gy as usize);
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return None;
        }
        Some((i * self.ny + j, gx - i as f64, gy - j as f64))
    }

    /// The smallest footprint clearance (m, at the grid's nodes) along the shortest path from
    /// `(x, y)` over its next `length` metres: how much room the way ahead leaves. Walks from the
    /// reached corner of the point's cell with the least cost to the cheapest neighbour each step (the
    /// grid's steepest descent, close to the Dijkstra path); `None` where the point's cell has no
    /// corner on a path to the goal.
    pub fn room_ahead(&self, x: f64, y: f64, length: f64) -> Option<f64> {
        let (k, _, _) = self.cell(x, y)?;
        let mut at = [k, k + 1, k + self.ny, k + self.ny + 1]
            .into_iter()
            .filter(|&n| self.values[n].is_finite())
            .min_by(|&a, &b| self.values[a].total_cmp(&self.values[b]))?;
        let (mut room, mut flown) = (self.room[at] as f64, 0.0);
        while flown < length {
            let (i, j) = ((at / self.ny) as i64, (at % self.ny) as i64);
            let step = NEIGHBOURS
                .into_iter()
                .filter(|&(di, dj)| (0..self.nx as i64).contains(&(i + di)) && (0..self.ny as i64).contains(&(j + dj)))
                .map(|(di, dj)| {
                    (
                        (i + di) as usize * self.ny + (j + dj) as usize,
                        if di != 0 && dj != 0 { std::f64::consts::SQRT_2 } else { 1.0 },
                    )
                })
                .filter(|&(n, _)| self.values[n] < self.values[at])
                .min_by(|a, b| self.values[a.0].total_cmp(&self.values[b.0]));
            let Some((next, stride)) = step else { break };
            at = next;
            flown += stride * self.h;
            room = room.min(self.room[at] as f64);
        }
        Some(room)
    }

    /// Node spacing of the grid, m.
    pub fn spacing(&self) -> f64 {
        self.h
    }

    /// Direction (rad, from north, clockwise) in which the cost-to-go falls fastest at `(x, y)`:
    /// where the shortest path leads.
    pub fn descent(&self, x: f64, y: f64) -> Option<f64> {
        self.at_and_descent(x, y).1
    }

    /// [`at`](Self::at) and [`descent`](Self::descent) together, sharing the lookup at `(x, y)`.
    pub fn at_and_descent(&self, x: f64, y: f64) -> (f64, Option<f64>) {
        let e = self.h;
        let (xp, xm, yp, ym) = (self.at(x + e, y), self.at(x - e, y), self.at(x, y + e), self.at(x, y - e));
        let c = self.at(x, y);
        let dx = if xp.is_finite() && xm.is_finite() {
            (xp - xm) / 2.0
        } else if xp.is_finite() {
            xp - c
        } else {
            c - xm
        };
        let dy = if yp.is_finite() && ym.is_finite() {
            (yp - ym) / 2.0
        } else if yp.is_finite() {
            yp - c
        } else {
            c - ym
        };
        (c, (dx.is_finite() && dy.is_finite() && (dx != 0.0 || dy != 0.0)).then(|| (-dy).atan2(-dx)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Obstacle, ObstacleShape, World};

    /// Dial's buckets give what a heap gives: on a scattered grid with weights across their whole
    /// range, several seeds far apart in value, the values equal a plain heap Dijkstra's.
    #[test]
    fn the_buckets_give_the_heaps_values() {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let (nx, ny, h) = (60, 45, 0.3);
        let passable: Vec<bool> = (0..nx * ny).map(|k| (k * 7919) % 13 != 0).collect();
        let w: Vec<f32> = (0..nx * ny).map(|k| 1.0 + ((k * 104_729) % 1000) as f32 / 1000.0).collect();
        let weight = |k: usize, n: usize| 0.5 * (w[k] + w[n]);
        let mut seeded = vec![f32::INFINITY; nx * ny];
        let seeds = [(5, 0.0), (2000, 7.5), (1234, 31.0)];
        for (k, d) in seeds {
            seeded[k] = d;
        }
        let mut buckets = seeded.clone();
        spread(&mut buckets, seeds.iter().map(|s| s.0).collect(), &passable, (nx, ny), h, (1.0, 2.0), weight);
        let mut heap = seeded;
        let mut open: BinaryHeap<Reverse<(u32, usize)>> =
            seeds.iter().map(|&(k, d)| Reverse((d.to_bits(), k))).collect();
        while let Some(Reverse((bits, k))) = open.pop() {
            let d = f32::from_bits(bits);
            if d > heap[k] {
                continue;
            }
            for (n, slanted) in steps(k, (nx, ny), |m| passable[m]) {
                let step = if slanted { (h * std::f64::consts::SQRT_2) as f32 } else { h as f32 };
                let nd = d + step * weight(k, n);
                if passable[n] && nd < heap[n] {
                    heap[n] = nd;
                    open.push(Reverse((nd.to_bits(), n)));
                }
            }
        }
        assert!(heap.iter().filter(|v| v.is_finite()).count() > nx * ny / 2, "most of the grid is reached");
        assert_eq!(buckets, heap);
    }

    #[test]
    fn the_cost_goes_round_a_wall_and_a_sealed_room_is_unreachable() {
        let bounds = Bounds { min: [0.0, -50.0], max: [100.0, 50.0] };
        // A wall across x = 50 from y = -30 to 30, and a sealed box around (20, 40).
        let wall = ObstacleShape::Rectangle { center: [50.0, 0.0], size: [2.0, 60.0], rotation: 0.0 };
        let room = ObstacleShape::Polygon {
            holes: Vec::new(),
            vertices: vec![
                [10.0, 30.0],
                [30.0, 30.0],
                [30.0, 48.0],
                [10.0, 48.0],
                [10.0, 46.0],
                [28.0, 46.0],
                [28.0, 32.0],
                [12.0, 32.0],
                [12.0, 46.0],
                [10.0, 46.0],
            ],
        };
        let world = World::new(vec![Obstacle::new(wall).unwrap(), Obstacle::new(room).unwrap()], Some(bounds));
        let field = ClearanceField::build(&world, 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, [90.0, 0.0], 1.5, 0.0, 1.0, 1_000_000);
        // Straight line from (10, 0) is 80 m; round the wall's end (y = 30 + clearance) is longer.
        let behind = nav.at(10.0, 0.0);
        assert!(behind > 80.0 + 2.0 * (31.0f64.hypot(40.0) - 40.0) - 2.0 && behind < 120.0, "{behind}");
        assert!((nav.at(80.0, 0.0) - 10.0).abs() < 0.6);
        assert!(nav.at(20.0, 39.0).is_infinite(), "inside the sealed room");
        // Behind the wall, a little east of its middle, the way leads east round its end (towards
        // (49, 31.5) from (40, 5): about 1.24 rad), not at the wall.
        let d = nav.descent(40.0, 5.0).unwrap();
        assert!(d > 0.9 && d < 1.6, "descent {d}");
    }

    #[test]
    fn from_a_pocket_narrower_than_the_footprint_the_way_leads_back_out() {
        // Two walls meeting at (60, 0) in a V open toward -x; at x = 52 the walls' inner faces are
        // about 2 m either side of the axis, too close for a 2 m footprint but not inside a wall.
        let bounds = Bounds { min: [0.0, -50.0], max: [100.0, 50.0] };
        let bar = |a: [f64; 2], b: [f64; 2]| {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            ObstacleShape::Rectangle {
                center: [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
                size: [dx.hypot(dy), 1.0],
                rotation: dy.atan2(dx),
            }
        };
        let world = World::new(
            vec![
                Obstacle::new(bar([40.0, -6.0], [60.5, 0.0])).unwrap(),
                Obstacle::new(bar([40.0, 6.0], [60.5, 0.0])).unwrap(),
            ],
            Some(bounds),
        );
        let field = ClearanceField::build(&world, 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, [90.0, 0.0], 2.0, 4.0, 1.0, 1_000_000);
        let (x, y) = (52.0, 0.0);
        assert!(
            world.distance(x, y) > 1.0 && world.distance(x, y) < 2.0,
            "the point is in the pocket: {}",
            world.distance(x, y)
        );
        let (c, way) = nav.at_and_descent(x, y);
        assert!(c.is_finite(), "a point the footprint cannot fit at still has a cost-to-go");
        // Deeper in is dearer, and the way leads out of the V (toward -x), not on toward the goal.
        assert!(nav.at(55.0, 0.0) > c && c > nav.at(48.0, 0.0), "{} {} {}", nav.at(55.0, 0.0), c, nav.at(48.0, 0.0));
        assert!(way.unwrap().cos() < -0.7, "descent {way:?}");
    }

    #[test]
    fn the_way_back_widens_and_never_leads_on_through_a_squeeze() {
        // A wall across x = 0 from y = -30 to 30 with a 2 m slot at y = 0, too narrow for a 1.5 m
        // footprint; the goal lies beyond it. Just short of the slot the footprint does not fit
        // either: the way back from there leads out the way the vehicle came, where the room grows,
        // not on through the slot, where it shrinks, however much nearer the goal that is.
        let bounds = Bounds { min: [-40.0, -40.0], max: [40.0, 40.0] };
        let wall = |y: f64| {
            Obstacle::new(ObstacleShape::Rectangle { center: [0.0, y], size: [2.0, 29.0], rotation: 0.0 }).unwrap()
        };
        let world = World::new(vec![wall(15.5), wall(-15.5)], Some(bounds));
        let field = ClearanceField::build(&world, 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, [20.0, 0.0], 1.5, 0.0, 0.25, 1_000_000);
        let (deeper, outer) = ((-1.3, 0.0), (-1.8, 0.0));
        for (x, y) in [deeper, outer] {
            let d = world.distance(x, y);
            assert!(d > 0.5 && d < 1.5, "({x}, {y}) is too close for the footprint yet outside the wall: {d}");
        }
        let (a, b) = (nav.at(deeper.0, deeper.1), nav.at(outer.0, outer.1));
        assert!(a.is_finite() && a > b, "deeper in {a}, farther out {b}");
        // Out round the end of the wall: more than twice its half-length.
        assert!(b > 60.0, "{b}");
    }

    #[test]
    fn from_a_pocket_the_grid_shows_shut_the_way_leads_out_through_its_widest_mouth() {
        // A 10 m x 10 m room (x 40-50, y -5-5) with a 2.1 m mouth in its -x wall and a 1.2 m slot
        // in its +x wall, toward the goal. A 2 m footprint passes the mouth with 5 cm to spare, which
        // the grid cannot see (its nodes' lower bounds show it shut), so no free path reaches the
        // room's free inside; the slot it does not pass at all.
        let bounds = Bounds { min: [0.0, -30.0], max: [100.0, 30.0] };
        let rect = |x: [f64; 2], y: [f64; 2]| {
            Obstacle::new(ObstacleShape::Rectangle {
                center: [(x[0] + x[1]) / 2.0, (y[0] + y[1]) / 2.0],
                size: [x[1] - x[0], y[1] - y[0]],
                rotation: 0.0,
            })
            .unwrap()
        };
        let world = World::new(
            vec![
                rect([39.0, 40.0], [-6.0, -1.05]),
                rect([39.0, 40.0], [1.05, 6.0]),
                rect([50.0, 51.0], [-6.0, -0.6]),
                rect([50.0, 51.0], [0.6, 6.0]),
                rect([39.0, 51.0], [5.0, 6.0]),
                rect([39.0, 51.0], [-6.0, -5.0]),
            ],
            Some(bounds),
        );
        let field = ClearanceField::build(&world, 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, [90.0, 0.0], 1.0, 0.0, 0.5, 1_000_000);
        assert!(nav.on_path(45.0, 0.0).is_none(), "the grid shows the room shut");
        let (inside, by_the_slot) = ((45.0, 0.0), (48.5, 0.0));
        let (c, way) = nav.at_and_descent(inside.0, inside.1);
        assert!(c.is_finite(), "a vehicle that drifted in still has a way out");
        // Out through the mouth (-x), even from beside the slot, which is nearer the goal.
        assert!(way.unwrap().cos() < -0.7, "descent {way:?}");
        let (slot, slot_way) = nav.at_and_descent(by_the_slot.0, by_the_slot.1);
        assert!(slot > c && slot_way.unwrap().cos() < -0.7, "beside the slot {slot} ({slot_way:?}), inside {c}");
    }

    #[test]
    fn the_room_ahead_is_the_narrowest_gap_within_the_length_looked_at() {
        // Two posts of radius 1 at (50, +-3) leave a gap of 4 m across the straight way to (90, 0):
        // a footprint of radius 0.5 on its centre line keeps 1.5 m.
        let bounds = Bounds { min: [0.0, -20.0], max: [100.0, 20.0] };
        let post = |y: f64| Obstacle::new(ObstacleShape::Circle { center: [50.0, y], radius: 1.0 }).unwrap();
        let world = World::new(vec![post(3.0), post(-3.0)], Some(bounds));
        let field = ClearanceField::build(&world, 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, [90.0, 0.0], 0.5, 0.0, 0.25, 1_000_000);
        // 20 m ahead of (10, 0) the nearest things are 20 m off: the field's cap less the footprint.
        let open = nav.room_ahead(10.0, 0.0, 20.0).unwrap();
        assert!((open - 9.5).abs() < 1e-3, "{open}");
        // 60 m ahead the way runs through the gap.
        let gap = nav.room_ahead(10.0, 0.0, 60.0).unwrap();
        assert!(gap > 1.2 && gap <= 1.5 + 1e-3, "{gap}");
        assert_eq!(nav.room_ahead(-5.0, 0.0, 60.0), None, "off the grid");
    }
}
