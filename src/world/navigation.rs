//! A navigation function: the length of the shortest path to the goal that keeps the footprint
//! clear, on a grid, by Dijkstra over 8-connected nodes (Brock and Khatib's global DWA uses one in
//! place of the heading-to-target term; the paper names it as the way out of local minima).
//! Built once per (map, goal, footprint) and shared.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::{Bounds, ClearanceField};

/// Values are metres of path, weighted near obstacles (see `build`).
pub struct CostToGo {
    origin: [f64; 2],
    h: f64,
    nx: usize,
    ny: usize,
    /// Metres to the goal; infinite where the goal cannot be reached.
    values: Vec<f32>,
    /// Distance (m) from the goal to the nearest obstacle or bound: the room a vehicle has to come
    /// to rest in once it is there (infinite unless given, see `with_goal_clearance`).
    pub goal_clearance: f64,
}

#[derive(PartialEq)]
struct Open(f32, usize);
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl CostToGo {
    /// Over `domain` at spacing `h` (widened to keep under `max_nodes`), nodes whose clearance lower
    /// bound exceeds `clear` are free. The goal's own node is the source even if it is not free.
    /// Within `margin` metres of the footprint touching, a step costs up to twice its length
    /// (quadratically in how far inside the margin it is), so that the shortest path keeps clear of
    /// walls and corners where the map leaves room, as a pilot would: the path hugging every corner
    /// is the one a vehicle that cannot pivot cannot follow.
    pub fn build(field: &ClearanceField, domain: &Bounds, goal: [f64; 2], clear: f64, margin: f64, h: f64, max_nodes: usize) -> Self {
        let (w, hgt) = (domain.max[0] - domain.min[0], domain.max[1] - domain.min[1]);
        let h = super::grid_spacing(w, hgt, h, max_nodes);
        let (nx, ny) = ((w / h).ceil() as usize + 1, (hgt / h).ceil() as usize + 1);
        let node = |k: usize| (domain.min[0] + (k / ny) as f64 * h, domain.min[1] + (k % ny) as f64 * h);
        let room: Vec<f32> = (0..nx * ny).map(|k| {
            let (x, y) = node(k);
            (field.lower_bound(x, y) - clear) as f32
        }).collect();
        let free: Vec<bool> = room.iter().map(|&c| c > 0.0).collect();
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
        let mut open = BinaryHeap::from([Open(values[g], g)]);
        let diagonal = (h * std::f64::consts::SQRT_2) as f32;
        while let Some(Open(d, k)) = open.pop() {
            if d > values[k] {
                continue;
            }
            let (i, j) = ((k / ny) as i64, (k % ny) as i64);
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let (ni, nj) = (i + di, j + dj);
                if ni < 0 || nj < 0 || ni >= nx as i64 || nj >= ny as i64 {
                    continue;
                }
                let n = ni as usize * ny + nj as usize;
                // A diagonal step must not cut the corner between two blocked nodes.
                if !free[n] || (di != 0 && dj != 0 && !(free[i as usize * ny + nj as usize] || free[ni as usize * ny + j as usize])) {
                    continue;
                }
                let nd = d + if di != 0 && dj != 0 { diagonal } else { h as f32 } * 0.5 * (weight(k) + weight(n));
                if nd < values[n] {
                    values[n] = nd;
                    open.push(Open(nd, n));
                }
            }
        }
        CostToGo { origin: domain.min, h, nx, ny, values, goal_clearance: f64::INFINITY }
    }

    /// The same, knowing how far the goal is from the nearest obstacle or bound (m).
    pub fn with_goal_clearance(mut self, clearance: f64) -> Self {
        self.goal_clearance = clearance;
        self
    }

    /// Metres to the goal from `(x, y)`: bilinear over the reachable corners of its cell (infinite
    /// if none is reachable or the point is off the grid).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let (gx, gy) = ((x - self.origin[0]) / self.h, (y - self.origin[1]) / self.h);
        if gx < 0.0 || gy < 0.0 {
            return f64::INFINITY;
        }
        let (i, j) = (gx as usize, gy as usize);
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return f64::INFINITY;
        }
        let (fx, fy) = (gx - i as f64, gy - j as f64);
        let k = i * self.ny + j;
        let corners = [(self.values[k], (1.0 - fx) * (1.0 - fy)), (self.values[k + 1], (1.0 - fx) * fy),
            (self.values[k + self.ny], fx * (1.0 - fy)), (self.values[k + self.ny + 1], fx * fy)];
        let (mut sum, mut weight) = (0.0, 0.0);
        for (v, w) in corners {
            if v.is_finite() {
                sum += v as f64 * w;
                weight += w;
            }
        }
        if weight > 1e-9 { sum / weight } else { f64::INFINITY }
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
        let dx = if xp.is_finite() && xm.is_finite() { (xp - xm) / 2.0 } else if xp.is_finite() { xp - c } else { c - xm };
        let dy = if yp.is_finite() && ym.is_finite() { (yp - ym) / 2.0 } else if yp.is_finite() { yp - c } else { c - ym };
        (c, (dx.is_finite() && dy.is_finite() && (dx != 0.0 || dy != 0.0)).then(|| (-dy).atan2(-dx)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Obstacle, ObstacleShape, World};

    #[test]
    fn the_cost_goes_round_a_wall_and_a_sealed_room_is_unreachable() {
        let bounds = Bounds { min: [0.0, -50.0], max: [100.0, 50.0] };
        // A wall across x = 50 from y = -30 to 30, and a sealed box around (20, 40).
        let wall = ObstacleShape::Rectangle { center: [50.0, 0.0], size: [2.0, 60.0], rotation: 0.0 };
        let room = ObstacleShape::Polygon { vertices: vec![[10.0, 30.0], [30.0, 30.0], [30.0, 48.0], [10.0, 48.0], [10.0, 46.0], [28.0, 46.0], [28.0, 32.0], [12.0, 32.0], [12.0, 46.0], [10.0, 46.0]] };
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
}
