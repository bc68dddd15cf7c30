//! Seeded map families (docs/reproduction.md, "The map suite") and the runner that flies every mode on
//! them. The suite's tables, not three anecdotes, are how a planner change is judged.

use std::collections::VecDeque;
use std::fmt::Write;
use std::sync::Arc;

use crate::api::{Engine, Map, ObstacleSpec, Scenario, SimulateRequest, StateSpec, WorldSpec};
use crate::critics::least_time;
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::scaling;
use crate::sim::Outcome;
use crate::vehicle::{RangeSensor, ResponseModel, Vehicle, Velocity};
use crate::window::Mode;
use crate::world::{Bounds, ClearanceField, CostToGo, Obstacle, ObstacleShape, Outline, World};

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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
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
    /// Thin posts with gaps from 0.6 m, flown by a robot-sized vehicle ([`small_vehicle`]).
    Posts,
    /// Two dense fields of circles leaving one straight corridor off to one side: every route is an S.
    SPassage,
    /// A light forest and one to four aircraft-sized moving obstacles (0-15 m/s, any course), each
    /// timed to cross the straight line from start to goal about when a vehicle flying it would be
    /// there: crossing, head-on and overtaking encounters. Not in [`Family::ALL`] (the still maps).
    Encounters,
    /// A BARN-like cluttered corridor: a 4.5 m square of 0.15 m cells across a 4.5 m wide corridor,
    /// filled by a cellular automaton and sent as an occupancy grid, flown by a ground robot whose
    /// map is what its lidar has seen ([`barn_robot`]). Not in [`Family::ALL`].
    Barn,
}

impl Family {
    pub const ALL: [Family; 7] = [
        Family::Forest,
        Family::City,
        Family::Corridor,
        Family::Wall,
        Family::DeadEnd,
        Family::Posts,
        Family::SPassage,
    ];
    /// Families whose maps have moving obstacles.
    pub const MOVING: [Family; 1] = [Family::Encounters];
    /// Families flown with the map revealed by a range sensor.
    pub const SENSED: [Family; 1] = [Family::Barn];
    pub fn name(self) -> &'static str {
        match self {
            Family::Forest => "forest",
            Family::City => "city",
            Family::Corridor => "corridor",
            Family::Wall => "wall",
            Family::DeadEnd => "dead_end",
            Family::Posts => "posts",
            Family::SPassage => "s_passage",
            Family::Encounters => "encounters",
            Family::Barn => "barn",
        }
    }
    pub fn by_name(name: &str) -> Option<Family> {
        Family::ALL.into_iter().chain(Family::MOVING).chain(Family::SENSED).find(|f| f.name() == name)
    }
    /// The vehicle that flies this family's maps.
    pub fn vehicle(self) -> Vehicle {
        match self {
            Family::Posts => small_vehicle(),
            Family::Barn => barn_robot(),
            _ => Vehicle::default(),
        }
    }
}

/// A robot-sized vehicle: 2 m/s, a 0.25 m footprint.
pub fn small_vehicle() -> Vehicle {
    Vehicle {
        vx_max: 2.0,
        vx_min: 0.0,
        vy_max: 1.0,
        ax_max: 1.0,
        ay_max: 1.0,
        omega_max: 1.57,
        omega_dot_max: 3.0,
        transition_speed: 1.0,
        radius: 0.25,
        tau_x: 0.5,
        tau_y: 0.7,
        tau_omega: 0.3,
        ..Vehicle::default()
    }
}

/// A ground robot of the BARN Challenge's size (a 0.508 x 0.430 m rectangle about its centre, its
/// outline measured near contact) at 2 m/s, with a 270-degree lidar of 10 m and one ray per degree.
pub fn barn_robot() -> Vehicle {
    let footprint = Outline::new(vec![[0.254, 0.215], [0.254, -0.215], [-0.254, -0.215], [-0.254, 0.215]]);
    Vehicle {
        radius: footprint.reach(),
        footprint: Some(footprint),
        sensor: Some(RangeSensor { fov: 270f64.to_radians(), range: 10.0, rays: 270 }),
        ..small_vehicle()
    }
}

/// The BARN family's field: `BARN_CELLS` x `BARN_CELLS` cells of `BARN_CELL` m from (0, -2.25).
const BARN_CELLS: usize = 30;
const BARN_CELL: f64 = 0.15;
const BARN_BOUNDS: Bounds = Bounds { min: [-2.2, -2.25], max: [6.3, 2.25] };

/// A cellular-automaton field of posts, as the BARN worlds were made: cells filled at random with
/// a drawn density, then smoothed one to three times (a free cell fills with 5 or more of its 8
/// neighbours filled, a filled one stays with 1 or more: lone cells vanish, crowded ground closes
/// into walls, and the density stays near the drawn one, 10-30 %).
fn cellular_field(rng: &mut Rng) -> Vec<i8> {
    let n = BARN_CELLS;
    let fill = rng.range(0.12, 0.30);
    let mut filled: Vec<bool> = (0..n * n).map(|_| rng.range(0.0, 1.0) < fill).collect();
    for _ in 0..rng.range(1.0, 4.0) as usize {
        let around = |i: usize, j: usize, f: &[bool]| {
            let mut k = 0;
            for (di, dj) in [(-1i64, -1i64), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)] {
                let (a, b) = (i as i64 + di, j as i64 + dj);
                if a >= 0 && b >= 0 && (a as usize) < n && (b as usize) < n && f[b as usize * n + a as usize] {
                    k += 1;
                }
            }
            k
        };
        filled = (0..n * n)
            .map(|k| {
                let c = around(k % n, k / n, &filled);
                if filled[k] { c >= 1 } else { c >= 5 }
            })
            .collect();
    }
    filled.into_iter().map(|f| if f { 100 } else { 0 }).collect()
}

const LENGTH: f64 = 260.0;
const HALF_WIDTH: f64 = 90.0;
const PAPER_BOUNDS: Bounds = Bounds { min: [-20.0, -HALF_WIDTH], max: [LENGTH + 10.0, HALF_WIDTH] };
/// Posts stand in x 1..9, y -3..3; start at x = 0, goal at x = 10.
const POSTS_BOUNDS: Bounds = Bounds { min: [-2.0, -3.5], max: [12.0, 3.5] };

/// Clearance margins scale with the footprint: 1 m for the paper's 1.5 m radius.
fn margin(vehicle: &Vehicle) -> f64 {
    vehicle.reach() * 2.0 / 3.0
}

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

/// The obstacles of one draw of `family` and the bounds around them.
fn obstacles(family: Family, rng: &mut Rng) -> (Vec<ObstacleShape>, Bounds) {
    let mut out = Vec::new();
    let mut bounds = PAPER_BOUNDS;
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
                        let vertices =
                            local.iter().map(|p| [cx + p[0] * c - p[1] * s, cy + p[0] * s + p[1] * c]).collect();
                        out.push(ObstacleShape::Polygon { vertices, holes: Vec::new() });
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
                    out.push(bar(
                        [a[0] + nx * off - ex, a[1] + ny * off - ey],
                        [b[0] + nx * off + ex, b[1] + ny * off + ey],
                        4.0,
                    ));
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
            out.push(ObstacleShape::Polygon { vertices, holes: Vec::new() });
        }
        Family::Posts => {
            // Centres at least 1 m apart leave gaps of 0.6 m and up between posts of radius 0.1-0.2 m;
            // near the top count the field is jammed and the draw settles for fewer posts.
            let n = rng.range(15.0, 31.0) as usize;
            let mut centres: Vec<[f64; 2]> = Vec::new();
            for _ in 0..100 * n {
                if centres.len() == n {
                    break;
                }
                let c = [rng.range(1.0, 9.0), rng.range(-3.0, 3.0)];
                if centres.iter().all(|p| (p[0] - c[0]).hypot(p[1] - c[1]) >= 1.0) {
                    centres.push(c);
                }
            }
            out.extend(centres.iter().map(|c| circle(c[0], c[1], rng.range(0.1, 0.2))));
            bounds = POSTS_BOUNDS;
        }
        Family::SPassage => {
            // Rows and columns of circles 6 m apart, radius 2-3 m: gaps of at most 2 m, closed to the
            // 3 m footprint. `u` is metres toward the corridor's side of the start-goal line.
            let side = if rng.range(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 };
            let (offset, width) = (rng.range(30.0, 55.0), rng.range(12.0, 16.0));
            let (near, far) = (offset - width / 2.0 - 3.0, offset + width / 2.0 + 3.0);
            // The near field reaches 30 m past the line, the far one 24 m past the corridor, and the
            // bounds run through the outermost rows, so no route gets round the fields.
            let near_rows = ((near + 30.0) / 6.0).ceil() as usize;
            let rows = (0..=near_rows).map(|k| near - 6.0 * k as f64).chain((0..=4).map(|k| far + 6.0 * k as f64));
            for u in rows {
                for i in 0..=16 {
                    out.push(circle(80.0 + 6.0 * i as f64, side * u, rng.range(2.0, 3.0)));
                }
            }
            let (lo, hi) = (side * (near - 6.0 * near_rows as f64), side * (far + 24.0));
            bounds = Bounds { min: [PAPER_BOUNDS.min[0], lo.min(hi)], max: [PAPER_BOUNDS.max[0], lo.max(hi)] };
        }
        Family::Barn => {
            let data = crate::world::GridData(cellular_field(rng));
            out.push(ObstacleShape::OccupancyGrid {
                origin: [0.0, BARN_BOUNDS.min[1]],
                resolution: BARN_CELL,
                width: BARN_CELLS,
                height: BARN_CELLS,
                data,
                occupied_threshold: 65,
                unknown: Default::default(),
            });
            bounds = BARN_BOUNDS;
        }
        Family::Encounters => {
            for _ in 0..rng.range(10.0, 25.0) as usize {
                out.push(circle(rng.range(30.0, LENGTH - 30.0), rng.range(-70.0, 70.0), rng.range(1.5, 3.0)));
            }
        }
    }
    (out, bounds)
}

/// The moving obstacles of one draw (drawn after its start and goal; none outside the encounters
/// family, whose other draws are then the same as before it existed). Each is placed by where it
/// meets the straight start-goal line: a point a fraction of the way along it, at the time a vehicle
/// at 8-25 m/s would be there, on any course at 0-15 m/s, so some cross, some meet head-on and some
/// are overtaken.
fn movers(family: Family, rng: &mut Rng, start: [f64; 2], goal: [f64; 2]) -> Vec<ObstacleSpec> {
    if family != Family::Encounters {
        return Vec::new();
    }
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let length = dx.hypot(dy);
    (0..rng.range(1.0, 5.0) as usize)
        .map(|_| {
            let along = rng.range(0.2, 0.8);
            let meet = [start[0] + along * dx, start[1] + along * dy];
            let when = along * length / rng.range(8.0, 25.0);
            let (speed, course) = (rng.range(0.0, 15.0), rng.range(-std::f64::consts::PI, std::f64::consts::PI));
            let velocity = [speed * course.cos(), speed * course.sin()];
            let center = [meet[0] - velocity[0] * when, meet[1] - velocity[1] * when];
            ObstacleSpec { shape: circle(center[0], center[1], rng.range(1.5, 4.0)), velocity: Some(velocity) }
        })
        .collect()
}

/// Start and goal of one draw, drawn after its obstacles.
fn ends(family: Family, rng: &mut Rng) -> ([f64; 2], [f64; 2]) {
    match family {
        Family::Posts => ([0.0, rng.range(-1.0, 1.0)], [10.0, rng.range(-1.0, 1.0)]),
        Family::Barn => ([-1.0, rng.range(-1.0, 1.0)], [5.6, rng.range(-1.0, 1.0)]),
        // Close to y = 0, so that the corridor's offset is its offset from the start-goal line.
        Family::SPassage => ([0.0, rng.range(-5.0, 5.0)], [LENGTH - 10.0, rng.range(-5.0, 5.0)]),
        _ => ([0.0, rng.range(-10.0, 10.0)], [LENGTH - 10.0, rng.range(-15.0, 15.0)]),
    }
}

/// Is there a path of free cells (of size `h`, with clearance over `clear`) from `a` to `b`?
fn connected(field: &ClearanceField, bounds: &Bounds, a: [f64; 2], b: [f64; 2], clear: f64, h: f64) -> bool {
    let nx = ((bounds.max[0] - bounds.min[0]) / h) as usize + 1;
    let ny = ((bounds.max[1] - bounds.min[1]) / h) as usize + 1;
    let cell = |p: [f64; 2]| (((p[0] - bounds.min[0]) / h) as usize, ((p[1] - bounds.min[1]) / h) as usize);
    let free =
        |i: usize, j: usize| field.lower_bound(bounds.min[0] + i as f64 * h, bounds.min[1] + j as f64 * h) > clear;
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

/// Map number `index` of `family` from `seed`: start at the south end heading north, goal near the
/// north end, and a path between them wider than the footprint by a margin on each side (1 m for the
/// paper's vehicle, scaled to the footprint for others).
pub fn generate(family: Family, seed: u64, index: usize) -> Scenario {
    generate_for(family, seed, index, &family.vehicle()).expect("the family's own vehicle always finds a map")
}

/// Draws tried for a clear path before [`generate_for`] gives up: the families' own vehicles need a
/// few at most, a vehicle far wider than the family's gaps would need them for ever.
const MAX_ATTEMPTS: usize = 1000;

/// [`generate`] for another vehicle (`hdwa suite --vehicle`): the same draws of obstacles, start
/// and goal, kept only where this vehicle's footprint (with its margin) has a clear path, and a
/// moving start no faster than the vehicle flies. This is how the planner's scaled defaults are
/// tried on vehicles the suite was not built around.
pub fn generate_for(family: Family, seed: u64, index: usize, vehicle: &Vehicle) -> Result<Scenario, String> {
    let vehicle = vehicle.clone();
    // The BARN worlds are kept where a disc a few centimetres wider than the footprint passes (as
    // the BARN Challenge's were): cluttered, not the wide lanes the other families keep.
    let margin = if family == Family::Barn { vehicle.reach() / 6.0 } else { margin(&vehicle) };
    let (speed, goal_radius, max_time) = match family {
        Family::Posts => (0.0, 0.3, 120.0),
        Family::Barn => (0.0, 0.3, 60.0),
        Family::SPassage => (0.0, 5.0, 300.0),
        _ => (5.0_f64.min(vehicle.vx_max), 5.0, 300.0),
    };
    let mut rng = Rng::new(seed.wrapping_mul(1_000_003).wrapping_add(index as u64 * 7919 + family as u64 * 104_729));
    for attempt in 0..MAX_ATTEMPTS {
        let (shapes, bounds) = obstacles(family, &mut rng);
        let (start, goal) = ends(family, &mut rng);
        let moving = movers(family, &mut rng, start, goal);
        let world = World::new(
            shapes.iter().cloned().map(|s| Obstacle::new(s).expect("generated shapes are valid")).collect(),
            Some(bounds),
        );
        let field = ClearanceField::build(&world, 10.0, margin / 2.0, 1_000_000);
        let clear = vehicle.reach() + margin;
        // A moving obstacle may pass through the goal later, but not sit on the start at t = 0.
        let start_free = moving.iter().all(|m| {
            Obstacle::new(m.shape.clone()).is_ok_and(|o| o.signed_distance(start[0], start[1]) > clear + 2.0 * margin)
        });
        if world.distance(start[0], start[1]) > clear + 2.0 * margin
            && start_free
            && world.distance(goal[0], goal[1]) > clear
            && connected(&field, &bounds, start, goal, clear, margin)
        {
            let distance = (goal[0] - start[0]).hypot(goal[1] - start[1]);
            let mut scenario = Scenario {
                name: format!("{}-{seed}-{index}", family.name()),
                description: format!("generated {} map {index} of seed {seed} (attempt {attempt})", family.name()),
                request: SimulateRequest {
                    origin: None,
                    route: Vec::new(),
                    max_time: f64::max(max_time, 3.0 * distance / vehicle.transition_speed.min(vehicle.vx_max)),
                    vehicle,
                    planner: PlannerParams::default(),
                    world: WorldSpec {
                        obstacles: shapes.into_iter().map(Into::into).chain(moving).collect(),
                        bounds: Some(bounds),
                    },
                    start: StateSpec { position: start, heading: 0.0, velocity: Velocity::new(speed, 0.0, 0.0) },
                    goal: Goal { position: goal, radius: goal_radius, then: None },
                },
            };
            if !can_brake_at_start(&scenario.request, world.distance(start[0], start[1])) {
                scenario.request.start.velocity = Velocity::ZERO;
                scenario
                    .description
                    .push_str(", starting at rest: the vehicle cannot brake from the moving start in the room it has");
            }
            return Ok(scenario);
        }
    }
    Err(format!(
        "no map {index} of {} (seed {seed}) in {MAX_ATTEMPTS} draws leaves a clear path for a footprint of radius {} m",
        family.name(),
        vehicle.reach()
    ))
}

/// Can every mode's planner brake to rest from `req`'s start, whose centre is `room` metres from
/// the nearest still obstacle? A flight from a start that cannot is lost before it begins (a
/// slow-braking vehicle flown with `--vehicle` met a wall 6 m ahead at the moving start and
/// collided in every mode), which says nothing about the planner; such a map starts at rest. Far
/// from everything (twice a lag's stopping distance, v (tau_x + dt) + v^2 / 2 a_x) no cycle is
/// needed.
fn can_brake_at_start(req: &SimulateRequest, room: f64) -> bool {
    let (v, vehicle) = (req.start.velocity.vx, &req.vehicle);
    let stopping = v * (vehicle.tau_x + req.planner.dt) + v * v / (2.0 * vehicle.ax_max);
    if v == 0.0 || room - vehicle.reach() > 2.0 * stopping {
        return true;
    }
    let engine = Engine::default();
    Mode::ALL.iter().all(|&mode| {
        let mut at = req.plan_at_start();
        at.planner.mode = mode;
        engine.plan(&at).is_ok_and(|p| p.status != crate::planner::PlanStatus::NoAdmissibleCommand)
    })
}

/// Length (m) of the shortest footprint-clear path from the start to the goal on `map`'s clearance
/// field (infinite if there is none). The 8-connected grid makes slanted paths up to 8 % too long.
pub fn path_length(map: &Map, req: &SimulateRequest) -> f64 {
    navigation(map, req).at(req.start.position[0], req.start.position[1])
}

/// Metres to the goal along footprint-clear paths (no extra cost near obstacles: the shortest).
fn navigation(map: &Map, req: &SimulateRequest) -> Arc<CostToGo> {
    map.navigation(req.goal.position, req.vehicle.reach(), 0.0, scaling::navigation_spacing(&req.vehicle))
}

/// The map's lower-bound time (s): the shortest footprint-clear path to the edge of the goal radius,
/// flown at full forward acceleration up to top speed.
fn lower_bound_time(map: &Map, req: &SimulateRequest) -> f64 {
    let distance = (path_length(map, req) - req.goal.radius).max(0.0);
    least_time(distance, req.start.velocity.vx, req.vehicle.ax_max, req.vehicle.vx_max)
}

/// One flight of the suite.
#[derive(Clone, Debug)]
pub struct Record {
    pub family: Family,
    /// The map's index within its family.
    pub index: usize,
    pub mode: Mode,
    pub outcome: Outcome,
    pub time: f64,
    pub min_clearance: f64,
    /// The map's lower-bound time, s (see [`least_time`]).
    pub t_lb: f64,
    /// For a `struck` flight: what hit the vehicle and what the vehicle was doing.
    pub cause: Option<String>,
}

/// What struck a vehicle at the end of `reply`: the moving obstacle nearest to it then (index among
/// the request's obstacles, size and speed), and the vehicle's own speed.
fn struck_cause(req: &SimulateRequest, reply: &crate::api::SimulateReply) -> Option<String> {
    let end = reply.trajectory.last()?;
    let (x, y) = (end.position[0], end.position[1]);
    let (i, mover) = req
        .world
        .obstacles
        .iter()
        .enumerate()
        .filter_map(|(i, o)| {
            Some((i, crate::world::Mover { obstacle: Obstacle::new(o.shape.clone()).ok()?, velocity: o.velocity? }))
        })
        .min_by(|a, b| a.1.distance(x, y, end.t).total_cmp(&b.1.distance(x, y, end.t)))?;
    let size = match &req.world.obstacles[i].shape {
        ObstacleShape::Circle { radius, .. } => format!("{radius:.1} m circle"),
        _ => "shape".into(),
    };
    let own = end.velocity.vx.hypot(end.velocity.vy);
    let doing = if own < 0.01 { "at rest".to_string() } else { format!("moving away at {own:.1} m/s") };
    Some(format!("obstacle {i} ({size}, {:.1} m/s) hit the vehicle {doing} at t = {:.1} s", mover.speed(), end.t))
}

/// Fly `modes` on `maps` maps of each family (in parallel on `threads` threads), one record per
/// flight, ordered by family, map and mode.
/// `vehicle` replaces every family's own vehicle (see [`generate_for`]); a map it finds no clear
/// path on is an error before anything is flown. `model`, if given, is the response model every
/// vehicle flies.
#[allow(clippy::too_many_arguments)]
pub fn run(
    engine: &Engine,
    seed: u64,
    maps: usize,
    families: &[Family],
    modes: &[Mode],
    planner: &PlannerParams,
    vehicle: Option<&Vehicle>,
    model: Option<ResponseModel>,
    threads: usize,
) -> Result<Vec<Record>, String> {
    run_observed(engine, seed, maps, families, modes, planner, vehicle, model, threads, &|_, _, _| {})
}

/// [`run`], calling `done(finished, total, &record)` as each flight ends: one call at a time, with
/// `finished` counting 1..=total in the order of the calls (`hdwa suite`'s progress line).
#[allow(clippy::too_many_arguments)]
pub fn run_observed(
    engine: &Engine,
    seed: u64,
    maps: usize,
    families: &[Family],
    modes: &[Mode],
    planner: &PlannerParams,
    vehicle: Option<&Vehicle>,
    model: Option<ResponseModel>,
    threads: usize,
    done: &(dyn Fn(usize, usize, &Record) + Sync),
) -> Result<Vec<Record>, String> {
    let mut scenarios = std::collections::HashMap::new();
    for &f in families {
        for i in 0..maps {
            scenarios.insert((f, i), generate_for(f, seed, i, vehicle.unwrap_or(&f.vehicle()))?);
        }
    }
    let jobs: Vec<(Family, usize, Mode)> =
        families.iter().flat_map(|&f| (0..maps).flat_map(move |i| modes.iter().map(move |&m| (f, i, m)))).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let records = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(family, index, mode)) = jobs.get(k) else { break };
                    let mut req = scenarios[&(family, index)].request.clone();
                    req.planner = PlannerParams { mode, ..planner.clone() };
                    if let Some(model) = model {
                        req.vehicle.model = model;
                    }
                    let reply = engine.simulate(&req, None).expect("generated maps are valid requests");
                    // The key the simulation built its map under (Engine::prepare), so this is a cache hit;
                    // the cost-to-go is cached on the map, so the other modes reuse it.
                    let reach = req.planner.clearance_horizon(&req.vehicle) + req.vehicle.reach();
                    let map = engine
                        .map(&req.world, reach, scaling::field_spacing(&req.vehicle))
                        .expect("generated maps are valid");
                    let t_lb = lower_bound_time(&map, &req);
                    let cause = (reply.outcome == Outcome::Struck).then(|| struck_cause(&req, &reply)).flatten();
                    let record = Record {
                        family,
                        index,
                        mode,
                        outcome: reply.outcome,
                        time: reply.time,
                        min_clearance: reply.min_clearance,
                        t_lb,
                        cause,
                    };
                    let mut records = records.lock().unwrap();
                    done(records.len() + 1, jobs.len(), &record);
                    records.push(record);
                }
            });
        }
    });
    let mut records = records.into_inner().unwrap();
    records.sort_by_key(|r| (r.family as usize, r.index, r.mode as usize));
    Ok(records)
}

fn median(mut values: Vec<f64>) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    (n > 0).then(|| if n % 2 == 1 { values[n / 2] } else { (values[n / 2 - 1] + values[n / 2]) / 2.0 })
}

/// A table entry: the value to `digits` decimals, or `-` when there is none.
fn figure(value: Option<f64>, digits: usize) -> String {
    value.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// One CSV line per flight, with a header (`hdwa suite --flights`).
pub fn flights_csv(records: &[Record]) -> String {
    let mut out = String::from("family,map,mode,outcome,time,min_clearance,t_lb\n");
    for r in records {
        out.push_str(&format!(
            "{},{},{},{},{:.2},{:.3},{:.2}\n",
            r.family.name(),
            r.index,
            r.mode.name(),
            r.outcome.name(),
            r.time,
            r.min_clearance,
            r.t_lb
        ));
    }
    out
}

/// Hybrid dominance over `records`: of the maps some other mode reached, on how many the hybrid
/// reached too within 1.05 x the best other mode's time.
fn dominance(records: &[&Record]) -> (usize, usize) {
    let mut maps: Vec<(usize, usize)> = records.iter().map(|r| (r.family as usize, r.index)).collect();
    maps.dedup();
    let (mut dominated, mut contested) = (0, 0);
    for key in maps {
        let time = |mode: Mode| {
            records
                .iter()
                .find(|r| (r.family as usize, r.index) == key && r.mode == mode && r.outcome == Outcome::Reached)
                .map(|r| r.time)
        };
        let Some(best) = [Mode::Holonomic, Mode::Nonholonomic].into_iter().filter_map(time).reduce(f64::min) else {
            continue;
        };
        contested += 1;
        if time(Mode::Hybrid).is_some_and(|t| t <= 1.05 * best) {
            dominated += 1;
        }
    }
    (dominated, contested)
}

/// The suite's two markdown tables: outcomes per family and mode, then the hybrid's dominance and
/// every mode's time over the map's lower bound, per family. An `all` row totals several families.
pub fn report(records: &[Record], families: &[Family], modes: &[Mode]) -> String {
    let mut groups: Vec<(&str, Vec<&Record>)> =
        families.iter().map(|&f| (f.name(), records.iter().filter(|r| r.family == f).collect())).collect();
    if families.len() > 1 {
        groups.push(("all", records.iter().collect()));
    }
    let mut out = String::new();
    // A `struck` column only where something moves, so that the still maps' tables keep their shape.
    let moving = families.iter().any(|f| Family::MOVING.contains(f));
    let struck_head = if moving { " struck |" } else { "" };
    let _ = writeln!(
        out,
        "| family | mode | success | collided |{struck_head} stalled | timeout | median time to target (s) | median smallest clearance (m) | smallest clearance (m) |"
    );
    let _ = writeln!(out, "|---|---|---|---|{}---|---|---|---|---|", if moving { "---|" } else { "" });
    for (name, group) in &groups {
        for &mode in modes {
            let flights: Vec<&Record> = group.iter().copied().filter(|r| r.mode == mode).collect();
            let count = |o: &[Outcome]| flights.iter().filter(|r| o.contains(&r.outcome)).count();
            let times = flights.iter().filter(|r| r.outcome == Outcome::Reached).map(|r| r.time).collect();
            let clearances: Vec<f64> = flights.iter().map(|r| r.min_clearance).collect();
            let smallest = clearances.iter().copied().reduce(f64::min);
            let struck = if moving { format!(" {} |", count(&[Outcome::Struck])) } else { String::new() };
            let _ = writeln!(
                out,
                "| {name} | {} | {}/{} | {} |{struck} {} | {} | {} | {} | {} |",
                mode.name(),
                count(&[Outcome::Reached]),
                flights.len(),
                count(&[Outcome::Collided]),
                count(&[Outcome::Stalled]),
                count(&[Outcome::Timeout, Outcome::Cancelled]),
                figure(median(times), 1),
                figure(median(clearances), 2),
                figure(smallest, 2),
            );
        }
    }
    let all_modes = Mode::ALL.iter().all(|m| modes.contains(m));
    out.push('\n');
    out.push_str("| family |");
    if all_modes {
        out.push_str(" hybrid within 1.05x of the best other mode |");
    }
    for mode in modes {
        let _ = write!(out, " {} time / t_lb (median) |", mode.name());
    }
    out.push_str(&format!("\n|---|{}\n", "---|".repeat(modes.len() + all_modes as usize)));
    for (name, group) in &groups {
        let _ = write!(out, "| {name} |");
        if all_modes {
            let (dominated, contested) = dominance(group);
            let _ = write!(out, " {dominated}/{contested} |");
        }
        for &mode in modes {
            let reached = group.iter().filter(|r| r.mode == mode && r.outcome == Outcome::Reached);
            let ratios = reached.filter(|r| r.t_lb > 0.0 && r.t_lb.is_finite()).map(|r| r.time / r.t_lb).collect();
            let _ = write!(out, " {} |", figure(median(ratios), 2));
        }
        out.push('\n');
    }
    let struck: Vec<&Record> = records.iter().filter(|r| r.outcome == Outcome::Struck).collect();
    if !struck.is_empty() {
        out.push_str("\nStruck flights:\n\n");
        for r in struck {
            let cause = r.cause.as_deref().unwrap_or("cause unknown");
            let _ = writeln!(out, "- {} map {}, {}: {cause}", r.family.name(), r.index, r.mode.name());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generation_is_seeded_and_valid() {
        let engine = Engine::default();
        for family in Family::ALL.into_iter().chain(Family::MOVING) {
            let a = generate(family, 7, 3);
            let b = generate(family, 7, 3);
            assert_eq!(a, b, "same seed, same map");
            assert_ne!(a.request.world, generate(family, 8, 3).request.world, "{} ignores the seed", family.name());
            engine.plan(&a.request.plan_at_start()).expect("generated request is valid");
            let map = engine.map(&a.request.world, 10.0, scaling::field_spacing(&a.request.vehicle)).unwrap();
            assert!(path_length(&map, &a.request).is_finite(), "{}: no footprint-clear path to the goal", a.name);
        }
    }

    #[test]
    fn another_vehicle_gets_the_same_draws_where_its_footprint_has_a_clear_path() {
        let engine = Engine::default();
        let slow = Vehicle { vx_max: 3.0, transition_speed: 2.0, radius: 0.8, ..Vehicle::default() };
        let own = generate(Family::Forest, 7, 3);
        let other = generate_for(Family::Forest, 7, 3, &slow).unwrap();
        assert_eq!(other.request.vehicle, slow);
        assert_eq!(other.request.start.velocity.vx, 3.0, "the moving start is capped at the vehicle's top speed");
        // A smaller footprint keeps the first draw's clear path, so the map is the family's own.
        assert_eq!(other.request.world, own.request.world);
        engine.plan(&other.request.plan_at_start()).expect("a valid request for that vehicle");
        let wide = Vehicle { radius: 40.0, ..Vehicle::default() };
        let e = generate_for(Family::Posts, 7, 3, &wide).unwrap_err();
        assert!(e.contains("radius 40 m"), "{e}");
    }

    #[test]
    fn a_vehicle_that_cannot_brake_from_the_moving_start_starts_at_rest_and_a_slow_one_gets_the_time_it_needs() {
        let engine = Engine::default();
        // Brakes at 1.5 m/s^2 behind a 3 m footprint: from 5 m/s it needs over 8 m.
        let heavy = Vehicle {
            vx_max: 25.0,
            vy_max: 3.0,
            ax_max: 1.5,
            ay_max: 1.0,
            omega_max: 0.3,
            omega_dot_max: 0.4,
            transition_speed: 12.0,
            radius: 3.0,
            ..Vehicle::default()
        };
        let mut at_rest = 0;
        for index in 0..4 {
            let req = generate_for(Family::Corridor, 97, index, &heavy).unwrap().request;
            at_rest += usize::from(req.start.velocity.vx == 0.0);
            for mode in Mode::ALL {
                let mut at = req.plan_at_start();
                at.planner.mode = mode;
                let plan = engine.plan(&at).unwrap();
                assert_ne!(
                    plan.status,
                    crate::planner::PlanStatus::NoAdmissibleCommand,
                    "map {index}, {}: an unsafe start",
                    mode.name()
                );
            }
        }
        assert!(at_rest >= 1, "this draw has a wall close ahead of one start");
        let slow = Vehicle { vx_max: 1.5, vy_max: 0.8, transition_speed: 0.7, radius: 0.15, ..Vehicle::default() };
        let req = generate_for(Family::Forest, 97, 0, &slow).unwrap().request;
        let distance =
            (req.goal.position[0] - req.start.position[0]).hypot(req.goal.position[1] - req.start.position[1]);
        assert!(req.max_time >= 3.0 * distance / 0.7, "{} s for {distance} m at 0.7 m/s", req.max_time);
    }

    /// The BARN family: an occupancy grid of the field's cells, varied from map to map, and the
    /// robot with its lidar on; a flight of it reaches with the map revealed as it goes.
    #[test]
    fn barn_maps_are_cellular_grids_flown_with_the_sensor_on() {
        let mut densities = Vec::new();
        for index in 0..4 {
            let req = generate(Family::Barn, 3, index).request;
            assert!(req.vehicle.sensor.is_some());
            let [o] = &req.world.obstacles[..] else { panic!("one grid") };
            let ObstacleShape::OccupancyGrid { width, height, data, .. } = &o.shape else { panic!("a grid") };
            assert_eq!((*width, *height, data.0.len()), (BARN_CELLS, BARN_CELLS, BARN_CELLS * BARN_CELLS));
            densities.push(data.0.iter().filter(|&&v| v == 100).count());
        }
        assert!(densities.iter().all(|&d| d > 20) && densities.windows(2).any(|w| w[0] != w[1]), "{densities:?}");
        let req = generate(Family::Barn, 3, 0).request;
        let reply = Engine::default().simulate(&req, None).unwrap();
        assert_eq!(reply.outcome, Outcome::Reached);
        assert!(reply.seen.is_some_and(|s| !s.points.is_empty()));
        // Planning on the returns alone, this robot turned round a post into one the first had
        // hidden (collided at 6.0 s); it may count only on space its rays have swept.
        let mut req = generate(Family::Barn, 1, 8).request;
        req.planner.mode = Mode::Nonholonomic;
        let reply = Engine::default().simulate(&req, None).unwrap();
        assert_ne!(reply.outcome, Outcome::Collided, "min clearance {}", reply.min_clearance);
        assert!(reply.min_clearance > 0.0);
    }

    #[test]
    fn posts_are_flown_by_the_small_vehicle_through_gaps_from_0_6_m() {
        for index in 0..5 {
            let req = generate(Family::Posts, 1, index).request;
            assert_eq!(req.vehicle, small_vehicle());
            let posts: Vec<([f64; 2], f64)> = req
                .world
                .obstacles
                .iter()
                .map(|o| match &o.shape {
                    ObstacleShape::Circle { center, radius } => (*center, *radius),
                    _ => panic!("posts are circles"),
                })
                .collect();
            assert!((15..=30).contains(&posts.len()), "{} posts", posts.len());
            for (i, (a, ra)) in posts.iter().enumerate() {
                for (b, rb) in &posts[i + 1..] {
                    assert!((a[0] - b[0]).hypot(a[1] - b[1]) - ra - rb >= 0.6 - 1e-9);
                }
            }
        }
    }

    #[test]
    fn an_s_passage_blocks_the_straight_line_and_detours_through_the_corridor() {
        let engine = Engine::default();
        for index in 0..4 {
            let req = generate(Family::SPassage, 1, index).request;
            assert!(req.world.obstacles.len() < 600);
            let map = engine.map(&req.world, 10.0, scaling::field_spacing(&req.vehicle)).unwrap();
            let (a, b) = (req.start.position, req.goal.position);
            let along = |t: f64| map.world.distance(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            assert!((0..=1000).any(|k| along(k as f64 / 1000.0) < req.vehicle.reach()), "the straight line is open");
            // No route runs along the line through the fields: the only way is the corridor.
            let nav = navigation(&map, &req);
            for x in (85..=175).step_by(5) {
                let t = (x as f64 - a[0]) / (b[0] - a[0]);
                assert!(nav.on_path(x as f64, a[1] + t * (b[1] - a[1])).is_none(), "reachable on the line at x = {x}");
            }
            // Even the tightest S (the corridor 30 m off, 16 m wide) is 1.7 % longer than the line.
            let (straight, path) = ((b[0] - a[0]).hypot(b[1] - a[1]), nav.at(a[0], a[1]));
            assert!(path.is_finite() && path > 1.01 * straight, "path {path:.1} m against {straight:.1} m straight");
        }
    }

    #[test]
    fn least_time_ramps_up_then_cruises() {
        // Never reaches top speed: sqrt(2 * 100 / 4) = 7.07 s.
        assert!((least_time(100.0, 0.0, 4.0, 30.0) - 50f64.sqrt()).abs() < 1e-12);
        // From 5 m/s: 6.25 s to 30 m/s over 109.375 m, then 140.625 m at 30 m/s (4.6875 s).
        assert!((least_time(250.0, 5.0, 4.0, 30.0) - 10.9375).abs() < 1e-12);
        // The small vehicle: 2 s and 2 m to 2 m/s, then 8 m in 4 s.
        assert!((least_time(10.0, 0.0, 1.0, 2.0) - 6.0).abs() < 1e-12);
        // Already at top speed.
        assert!((least_time(60.0, 30.0, 4.0, 30.0) - 2.0).abs() < 1e-12);
        assert_eq!(least_time(0.0, 0.0, 1.0, 2.0), 0.0);
    }
}
