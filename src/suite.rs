//! A seeded generator of map families (design.md's suite) and the runner that flies every mode on
//! them. The suite's table, not three anecdotes, is how a planner change is judged.

use std::collections::VecDeque;


use crate::api::{Engine, Scenario, SimulateRequest, StateSpec, WorldSpec};
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::sim::Outcome;
use crate::vehicle::{Vehicle, Velocity};
use crate::window::Mode;
use crate::world::{Bounds, ClearanceField, Obstacle, ObstacleShape, World};

/// SplitMix64: a few lines of well-known, seedable randomness.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Random circles (trees) across the way.
    Forest,
    /// Rotated rectangular blocks and concave (L-shaped) buildings on a jittered grid.
    City,
    /// A corridor with one or two bends, walled by rectangles.
    Corridor,
    /// A wall across the path shortly before the target, off-centre (paper Fig. 15-16).
    Wall,
    /// A U-shaped building open toward the start with the target behind it.
    DeadEnd,
}

impl Family {
    pub const ALL: [Family; 5] = [Family::Forest, Family::City, Family::Corridor, Family::Wall, Family::DeadEnd];
    pub fn name(self) -> &'static str {
        match self {
            Family::Forest => "forest",
            Family::City => "city",
            Family::Corridor => "corridor",
            Family::Wall => "wall",
            Family::DeadEnd => "dead_end",
        }
    }
}

const LENGTH: f64 = 260.0;
const HALF_WIDTH: f64 = 90.0;

fn circle(x: f64, y: f64, r: f64) -> ObstacleShape {
    ObstacleShape::Circle { center: [x, y], radius: r }
}

fn rect(x: f64, y: f64, l: f64, w: f64, rot: f64) -> ObstacleShape {
    ObstacleShape::Rectangle { center: [x, y], size: [l, w], rotation: rot }
}

/// A bar from `a` to `b` of width `w`.
fn bar(a: [f64; 2], b: [f64; 2], w: f64) -> ObstacleShape {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    rect((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, (dx * dx + dy * dy).sqrt(), w, dy.atan2(dx))
}

fn obstacles(family: Family, rng: &mut Rng) -> Vec<ObstacleShape> {
    let mut out = Vec::new();
    match family {
        Family::Forest => {
            let n = rng.range(40.0, 90.0) as usize;
            for _ in 0..n {
                out.push(circle(rng.range(30.0, LENGTH - 30.0), rng.range(-70.0, 70.0), rng.range(1.5, 4.0)));
            }
        }
        Family::City => {
            let mut x = 35.0;
            while x < LENGTH - 40.0 {
                let mut y = -75.0;
                while y < 75.0 {
                    let (cx, cy) = (x + rng.range(-4.0, 4.0), y + rng.range(-4.0, 4.0));
                    if rng.range(0.0, 1.0) < 0.3 {
                        // An L-shaped building, rotated.
                        let (a, b) = (rng.range(10.0, 20.0), rng.range(4.0, 8.0));
                        let rot = rng.range(-0.4, 0.4);
                        let local = [[0.0, 0.0], [a, 0.0], [a, b], [b, b], [b, a], [0.0, a]];
                        let (c, s) = (rot.cos(), rot.sin());
                        let vertices = local.iter().map(|p| [cx + p[0] * c - p[1] * s, cy + p[0] * s + p[1] * c]).collect();
                        out.push(ObstacleShape::Polygon { vertices });
                    } else if rng.range(0.0, 1.0) < 0.85 {
                        out.push(rect(cx, cy, rng.range(8.0, 20.0), rng.range(8.0, 20.0), rng.range(-0.5, 0.5)));
                    }
                    y += rng.range(28.0, 38.0);
                }
                x += rng.range(30.0, 42.0);
            }
        }
        Family::Corridor => {
            let width = rng.range(14.0, 22.0);
            let bends = if rng.range(0.0, 1.0) < 0.5 { 1 } else { 2 };
            let mut pts = vec![[20.0, 0.0]];
            let mut y = 0.0;
            for i in 1..=bends {
                let x = 20.0 + (LENGTH - 60.0) * i as f64 / (bends as f64 + 1.0);
                y += rng.range(-35.0, 35.0);
                pts.push([x, y.clamp(-50.0, 50.0)]);
            }
            pts.push([LENGTH - 40.0, pts.last().unwrap()[1]]);
            for w in pts.windows(2) {
                let (a, b) = (w[0], w[1]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let len = (dx * dx + dy * dy).sqrt();
                let (nx, ny) = (-dy / len, dx / len);
                for side in [-1.0, 1.0] {
                    let off = side * (width / 2.0 + 2.0);
                    // Overlap the joints a little so bends have no gap.
                    let (ex, ey) = (dx / len * 6.0, dy / len * 6.0);
                    out.push(bar([a[0] + nx * off - ex, a[1] + ny * off - ey], [b[0] + nx * off + ex, b[1] + ny * off + ey], 4.0));
                }
            }
        }
        Family::Wall => {
            let x = LENGTH - 10.0 - rng.range(25.0, 45.0);
            let half = rng.range(8.0, 20.0);
            let off = rng.range(-6.0, 6.0);
            out.push(rect(x, off, 3.0, 2.0 * half, rng.range(-0.2, 0.2)));
            for _ in 0..rng.range(10.0, 30.0) as usize {
                let (cx, cy) = (rng.range(30.0, x - 25.0), rng.range(-70.0, 70.0));
                if cy.abs() > 8.0 {
                    out.push(circle(cx, cy, rng.range(2.0, 4.0)));
                }
            }
        }
        Family::DeadEnd => {
            let x = LENGTH - 10.0 - rng.range(30.0, 50.0);
            let (depth, half, t) = (rng.range(20.0, 35.0), rng.range(10.0, 18.0), 3.0);
            let off = rng.range(-5.0, 5.0);
            // A U open toward the start (south), concave.
            let vertices = vec![
                [x - depth, off - half - t],
                [x + t, off - half - t],
                [x + t, off + half + t],
                [x - depth, off + half + t],
                [x - depth, off + half],
                [x, off + half],
                [x, off - half],
                [x - depth, off - half],
            ];
            out.push(ObstacleShape::Polygon { vertices });
        }
    }
    out
}

/// Is there a path of free cells (footprint plus `margin` clear) from `a` to `b`?
fn connected(field: &ClearanceField, bounds: &Bounds, a: [f64; 2], b: [f64; 2], clear: f64) -> bool {
    let h = 1.0;
    let nx = ((bounds.max[0] - bounds.min[0]) / h) as usize + 1;
    let ny = ((bounds.max[1] - bounds.min[1]) / h) as usize + 1;
    let cell = |p: [f64; 2]| (((p[0] - bounds.min[0]) / h) as usize, ((p[1] - bounds.min[1]) / h) as usize);
    let free = |i: usize, j: usize| field.lower_bound(bounds.min[0] + i as f64 * h, bounds.min[1] + j as f64 * h) > clear;
    let (start, goal) = (cell(a), cell(b));
    let mut seen = vec![false; nx * ny];
    let mut queue = VecDeque::from([start]);
    seen[start.0 * ny + start.1] = true;
    while let Some((i, j)) = queue.pop_front() {
        if (i, j) == goal {
            return true;
        }
        for (di, dj) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if ni < 0 || nj < 0 || ni as usize >= nx || nj as usize >= ny {
                continue;
            }
            let (ni, nj) = (ni as usize, nj as usize);
            if !seen[ni * ny + nj] && free(ni, nj) {
                seen[ni * ny + nj] = true;
                queue.push_back((ni, nj));
            }
        }
    }
    false
}

/// Map number `index` of `family` from `seed`: start at the south end heading north at 5 m/s, goal
/// near the north end, and a path at least 1 m wider than the footprint between them.
pub fn generate(family: Family, seed: u64, index: usize) -> Scenario {
    let vehicle = Vehicle::default();
    let bounds = Bounds { min: [-20.0, -HALF_WIDTH], max: [LENGTH + 10.0, HALF_WIDTH] };
    let mut rng = Rng::new(seed.wrapping_mul(1_000_003).wrapping_add(index as u64 * 7919 + family as u64 * 104_729));
    for attempt in 0.. {
        let shapes = obstacles(family, &mut rng);
        let start = [0.0, rng.range(-10.0, 10.0)];
        let goal = [LENGTH - 10.0, rng.range(-15.0, 15.0)];
        let world = World::new(shapes.iter().cloned().map(|s| Obstacle::new(s).expect("generated shapes are valid")).collect(), Some(bounds));
        let field = ClearanceField::build(&world, 10.0, 0.5, 1_000_000);
        let clear = vehicle.radius + 1.0;
        if world.distance(start[0], start[1]) > clear + 2.0 && world.distance(goal[0], goal[1]) > clear && connected(&field, &bounds, start, goal, clear) {
            return Scenario {
                name: format!("{}-{seed}-{index}", family.name()),
                description: format!("generated {} map {index} of seed {seed} (attempt {attempt})", family.name()),
                request: SimulateRequest {
                    vehicle,
                    planner: PlannerParams::default(),
                    world: WorldSpec { obstacles: shapes, bounds: Some(bounds) },
                    start: StateSpec { position: start, heading: 0.0, velocity: Velocity::new(5.0, 0.0, 0.0) },
                    goal: Goal { position: goal, radius: 5.0 },
                    max_time: 300.0,
                },
            };
        }
    }
    unreachable!("the loop only ends by returning")
}

/// Aggregate of one (family, mode) cell of the suite table.
#[derive(Clone, Debug, Default)]
pub struct Cell {
    pub runs: usize,
    pub reached: usize,
    pub collided: usize,
    pub stalled: usize,
    pub timeout: usize,
    pub time_sum: f64,
    pub min_clearance: f64,
}

/// Fly every mode on `maps` maps of each family (in parallel on `threads` threads).
pub fn run(engine: &Engine, seed: u64, maps: usize, families: &[Family], planner: &PlannerParams, threads: usize) -> Vec<(Family, Mode, Cell)> {
    let jobs: Vec<(Family, usize, Mode)> = families
        .iter()
        .flat_map(|&f| (0..maps).flat_map(move |i| Mode::ALL.into_iter().map(move |m| (f, i, m))))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(family, index, mode)) = jobs.get(k) else { break };
                    let mut req = generate(family, seed, index).request;
                    req.planner = PlannerParams { mode, ..planner.clone() };
                    let reply = engine.simulate(&req, None).expect("generated maps are valid requests");
                    results.lock().unwrap().push((family, mode, reply.outcome, reply.time, reply.min_clearance));
                }
            });
        }
    });
    let results = results.into_inner().unwrap();
    let mut table = Vec::new();
    for &family in families {
        for mode in Mode::ALL {
            let mut c = Cell { min_clearance: f64::INFINITY, ..Cell::default() };
            for (f, m, outcome, time, clearance) in &results {
                if *f != family || *m != mode {
                    continue;
                }
                c.runs += 1;
                c.min_clearance = c.min_clearance.min(*clearance);
                match outcome {
                    Outcome::Reached => {
                        c.reached += 1;
                        c.time_sum += time;
                    }
                    Outcome::Collided => c.collided += 1,
                    Outcome::Stalled => c.stalled += 1,
                    Outcome::Timeout | Outcome::Cancelled => c.timeout += 1,
                }
            }
            table.push((family, mode, c));
        }
    }
    table
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generation_is_seeded_and_valid() {
        for family in Family::ALL {
            let a = generate(family, 7, 3);
            let b = generate(family, 7, 3);
            assert_eq!(a, b, "same seed, same map");
            assert_ne!(a.request.world, generate(family, 8, 3).request.world, "{} ignores the seed", family.name());
            Engine::default().plan(&a.request.plan_at_start()).expect("generated request is valid");
        }
    }
}
