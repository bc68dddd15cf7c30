//! A simulated flight whose map is what its range sensor has seen (`vehicle.sensor`): at every cycle
//! the sensor casts its rays from where the vehicle is against the true map, and the planner plans
//! on what they showed. Contact is refereed against the true map, as in every flight.
//!
//! Two maps come out of what was seen, one for each thing the planner asks:
//! - where to go (the navigation function): the returns alone, unseen space free, so that the way
//!   to the target leads through what has not been looked at yet;
//! - what is safe (the clearance field the rollouts and the braking check read): the returns, and
//!   every cell no ray has swept as an obstacle, so that the vehicle only ever counts on stopping in
//!   space it has seen to be empty. Without it a robot turned round a post into a second one the
//!   first had hidden, faster than it could stop (`barn` family, seed 1, map 8).

use std::collections::HashMap;
use std::sync::atomic::AtomicBool;

use super::{Engine, Map, SimulateRequest};
use crate::objective::Objective;
use crate::planner::Planner;
use crate::sim::{Budget, Flight, Sortie};
use crate::vehicle::{RangeSensor, State, Vehicle};
use crate::world::raycast::first_hit;
use crate::world::{
    Bounds, ClearanceField, GridData, Obstacle, ObstacleShape, Outline, Traffic, Unknown, World, outline,
};

/// The returns seen so far, one per cell of half the clearance field's spacing (the first return
/// in a cell stands for it: more in one cell would add nothing the field shows), each with the time
/// it was first seen; and the cells of a grid over the map that the sensor's rays (or the vehicle's
/// own footprint) have swept.
pub struct Seen {
    cell: f64,
    index: HashMap<(i64, i64), usize>,
    pub points: Vec<[f64; 2]>,
    pub t: Vec<f64>,
    swept: Swept,
}

/// A grid of `side` m cells from `origin`: swept (seen empty) or not.
struct Swept {
    origin: [f64; 2],
    side: f64,
    width: usize,
    height: usize,
    empty: Vec<bool>,
}

impl Swept {
    /// Marks the cells a scan from `origin` showed empty: those whose centres lie between two
    /// neighbouring rays (of the `ranges` spread evenly over `fov` from `start`, clockwise like
    /// heading) and nearer than the shorter of them. Each cell in the scan's reach is tested once,
    /// by its bearing: linear in the cells, whatever the number of rays.
    fn fan(&mut self, origin: [f64; 2], start: f64, fov: f64, ranges: &[f64]) {
        let reach = ranges.iter().fold(0.0_f64, |m, &r| m.max(r));
        let step = fov / ranges.len() as f64;
        for (i, j) in self.cells_in([origin[0] - reach, origin[1] - reach], [origin[0] + reach, origin[1] + reach]) {
            let c = [self.origin[0] + (i as f64 + 0.5) * self.side, self.origin[1] + (j as f64 + 0.5) * self.side];
            let (dx, dy) = (c[0] - origin[0], c[1] - origin[1]);
            let d = dx.hypot(dy);
            let bearing = (dy.atan2(dx) - start).rem_euclid(std::f64::consts::TAU);
            if d > reach || bearing > fov {
                continue;
            }
            // Rays sit at the middle of their steps: k + 0.5 steps from the start.
            let k = (bearing / step - 0.5).clamp(0.0, (ranges.len() - 1) as f64);
            let shorter = ranges[k.floor() as usize].min(ranges[k.ceil() as usize]);
            if d < shorter {
                self.empty[j * self.width + i] = true;
            }
        }
    }

    /// Marks the cells whose centres lie within `r` of `p`.
    fn disc(&mut self, p: [f64; 2], r: f64) {
        for (i, j) in self.cells_in([p[0] - r, p[1] - r], [p[0] + r, p[1] + r]) {
            let c = [self.origin[0] + (i as f64 + 0.5) * self.side, self.origin[1] + (j as f64 + 0.5) * self.side];
            if (c[0] - p[0]).hypot(c[1] - p[1]) <= r {
                self.empty[j * self.width + i] = true;
            }
        }
    }

    /// Marks the cells that overlap `poly` (world frame): where an outline stood, refereed clear.
    fn polygon(&mut self, poly: &[[f64; 2]]) {
        let Some(b) = Bounds::around(poly) else { return };
        for (i, j) in self.cells_in(b.min, b.max) {
            let [x, y] = [self.origin[0] + i as f64 * self.side, self.origin[1] + j as f64 * self.side];
            let square = [[x, y], [x + self.side, y], [x + self.side, y + self.side], [x, y + self.side]];
            if outline::polygons_distance(&square, poly) <= 0.0 {
                self.empty[j * self.width + i] = true;
            }
        }
    }

    fn cells_in(&self, lo: [f64; 2], hi: [f64; 2]) -> impl Iterator<Item = (usize, usize)> + use<> {
        let index = |v: f64, o: f64, n: usize| (((v - o) / self.side).floor().max(0.0) as usize).min(n);
        let (i0, i1) = (index(lo[0], self.origin[0], self.width), index(hi[0], self.origin[0], self.width - 1) + 1);
        let (j0, j1) = (index(lo[1], self.origin[1], self.height), index(hi[1], self.origin[1], self.height - 1) + 1);
        (j0..j1).flat_map(move |j| (i0..i1).map(move |i| (i, j)))
    }

    /// The unswept cells as an occupancy grid whose unknown cells are obstacles.
    fn grid(&self) -> ObstacleShape {
        let data = self.empty.iter().map(|&e| if e { 0 } else { -1 }).collect();
        ObstacleShape::OccupancyGrid {
            origin: self.origin,
            resolution: self.side,
            width: self.width,
            height: self.height,
            data: GridData(data),
            occupied_threshold: 65,
            unknown: Unknown::Obstacle,
        }
    }
}

/// Nodes of the maps a sensed flight builds each cycle (and cells of its swept grid): on a map
/// larger than this at the footprint's field spacing, both are coarser, so that a cycle costs a
/// few milliseconds whatever the map (the field's slack grows with the spacing).
const SENSED_NODES: f64 = 250_000.0;

/// Work a sensed flight may take, in node visits (cycles x (three maps' worth of nodes + 64 tracer
/// steps per ray)): about half a minute of one core, well under the service's deadline. Measured:
/// the narrow passage with a 270-ray lidar, 80 cycles of 7.7e5 visits in 4.2 s (1.5e7 a second).
pub const MAX_SENSED_WORK: f64 = 4.0e8;

/// What [`fly`] may cost at most, in node visits, for `max_time` / `dt` cycles.
pub fn work(req: &SimulateRequest, sensor: &RangeSensor) -> f64 {
    let area = area(req, sensor);
    let side = spacing(&area, crate::scaling::field_spacing(&req.vehicle));
    let nodes = (area.max[0] - area.min[0]) * (area.max[1] - area.min[1]) / (side * side);
    // An outline's swept grid has cells of half the spacing: four times the cells.
    let swept = if req.vehicle.footprint.is_some() { 4.0 * nodes } else { nodes };
    (req.max_time / req.planner.dt).ceil() * (2.0 * nodes + swept + 64.0 * sensor.rays as f64)
}

/// The spacing (m) of a sensed flight's maps over `area`: the field's, or coarser on a large map.
fn spacing(area: &Bounds, field: f64) -> f64 {
    let (w, h) = (area.max[0] - area.min[0], area.max[1] - area.min[1]);
    // A little over the node count's square root, so that the field's own spacing rule (which
    // keeps 1 % to spare) lands on this one and the field lies on the swept grid's lattice.
    field.max((w * h / SENSED_NODES).sqrt() * 1.05)
}

impl Seen {
    /// Nothing seen yet over `area`, in cells of `side` m.
    fn new(cell: f64, area: Bounds, side: f64) -> Self {
        let (w, h) = (area.max[0] - area.min[0], area.max[1] - area.min[1]);
        let (width, height) = ((w / side).ceil().max(1.0) as usize, (h / side).ceil().max(1.0) as usize);
        let swept = Swept { origin: area.min, side, width, height, empty: vec![false; width * height] };
        Seen { cell, index: HashMap::new(), points: Vec::new(), t: Vec::new(), swept }
    }

    /// Casts every ray of `sensor` from `state` at time `t`, and marks the fan between neighbouring
    /// rays (to their returns, or their range) and the footprint as seen empty. Whether any
    /// return was new.
    fn look(&mut self, world: &World, state: &State, sensor: &RangeSensor, footprint: Footprint, t: f64) -> bool {
        let before = self.points.len();
        let origin = [state.x, state.y];
        let start = state.heading - sensor.fov / 2.0;
        let mut ranges = Vec::with_capacity(sensor.rays);
        for k in 0..sensor.rays {
            let angle = start + sensor.fov * (k as f64 + 0.5) / sensor.rays as f64;
            let hit = first_hit(world, origin, angle, sensor.range);
            ranges.push(hit.map_or(sensor.range, |p| (p[0] - origin[0]).hypot(p[1] - origin[1])));
            let Some(p) = hit else { continue };
            let key = ((p[0] / self.cell).floor() as i64, (p[1] / self.cell).floor() as i64);
            if let std::collections::hash_map::Entry::Vacant(e) = self.index.entry(key) {
                e.insert(self.points.len());
                self.points.push(p);
                self.t.push(t);
            }
        }
        self.swept.fan(origin, start, sensor.fov, &ranges);
        // Where the vehicle is, nothing is (it was refereed clear): the cells its footprint
        // touches, so that no unswept square overlaps it.
        match footprint {
            Footprint::Disc(radius) => self.swept.disc(origin, radius + self.swept.side * std::f64::consts::SQRT_2),
            Footprint::Outline(o) => {
                let mut placed = Vec::new();
                o.place(state.x, state.y, state.heading, &mut placed);
                self.swept.polygon(&placed);
            }
        }
        self.points.len() > before
    }
}

/// What the vehicle's own footprint clears of the swept grid where it stands.
#[derive(Clone, Copy)]
enum Footprint<'a> {
    Disc(f64),
    Outline(&'a Outline),
}

/// A map of `obstacles` within the true bounds.
fn map_of(engine: &Engine, obstacles: Vec<Obstacle>, bounds: Option<Bounds>, reach: f64, spacing: f64) -> Map {
    let world = World::new(obstacles, bounds);
    let field = ClearanceField::build(&world, reach, spacing, engine.limits.field_nodes);
    Map::new(world, field)
}

fn returns(seen: &Seen) -> Obstacle {
    Obstacle::new(ObstacleShape::Points { points: seen.points.clone() }).expect("a point set always builds")
}

/// For guidance: the returns alone.
fn guide_map(engine: &Engine, seen: &Seen, bounds: Option<Bounds>, reach: f64, spacing: f64) -> Map {
    map_of(engine, vec![returns(seen)], bounds, reach, spacing)
}

/// For safety: the returns, and every cell no ray has swept.
fn safe_map(engine: &Engine, seen: &Seen, bounds: Option<Bounds>, reach: f64, spacing: f64) -> Map {
    let unswept = Obstacle::new(seen.swept.grid()).expect("the swept grid is width * height cells");
    map_of(engine, vec![returns(seen), unswept], bounds, reach, spacing)
}

/// The area the swept grid covers: the bounds, or without them the start and the goal widened by
/// the sensor's range.
fn area(req: &SimulateRequest, sensor: &RangeSensor) -> Bounds {
    req.world.bounds.unwrap_or_else(|| {
        let (s, g) = (req.start.position, req.goal.position);
        Bounds { min: [s[0].min(g[0]), s[1].min(g[1])], max: [s[0].max(g[0]), s[1].max(g[1])] }.expanded(sensor.range)
    })
}

/// A planner guided by `guide`'s navigation function.
fn planner(vehicle: &Vehicle, req: &SimulateRequest, guide: Map, goal: &crate::rollout::Goal) -> Planner {
    super::planner_for(vehicle, &req.planner, &std::sync::Arc::new(guide), goal)
}

/// Flies `req` with `sensor`, refereed against `truth`: the flight, the objective it was scored
/// with (for the reply's term names) and what the sensor saw.
pub fn fly(
    engine: &Engine,
    req: &SimulateRequest,
    truth: &Map,
    traffic: &Traffic,
    sensor: RangeSensor,
    cancel: Option<&AtomicBool>,
) -> (Flight, Objective, Seen) {
    let area = area(req, &sensor);
    let spacing = spacing(&area, crate::scaling::field_spacing(&req.vehicle).max(engine.limits.field_spacing));
    let reach = super::field_reach(req.planner.clearance_horizon(&req.vehicle) + req.vehicle.keep_out());
    // The safe map stands for the truth to within a swept cell's diagonal (a cell is swept by its
    // centre, or wholly where the footprint touched it) plus a return cell's (the first return in
    // one stands for it). A disc is measured through the field, whose own slack is of that size; an
    // outline is measured exactly, so it keeps that much more margin, on finer cells.
    let footprint = req.vehicle.footprint.as_ref().map_or(Footprint::Disc(req.vehicle.reach()), Footprint::Outline);
    let (side, cell) = match footprint {
        Footprint::Disc(_) => (spacing, spacing / 2.0),
        Footprint::Outline(_) => (spacing / 2.0, spacing / 8.0),
    };
    let mut vehicle = req.vehicle.clone();
    if let Footprint::Outline(_) = footprint {
        vehicle.margin += (side + cell) * std::f64::consts::SQRT_2;
    }
    let mut seen = Seen::new(cell, area, side);
    let start = State::from(&req.start);
    seen.look(&truth.world, &start, &sensor, footprint, 0.0);
    let bounds = truth.world.bounds;
    let route = super::targets(&req.route, &req.goal);
    let mut planner = planner(&vehicle, req, guide_map(engine, &seen, bounds, reach, spacing), &route[0]);
    let budget = Budget::for_vehicle(req.max_time, &req.vehicle);
    let mut sortie = Sortie::new(&planner, &truth.world, traffic, &start, &route, budget);
    loop {
        // Every look sweeps new space, so the safety map is built anew each cycle; the guidance
        // only when a return was new.
        if seen.look(&truth.world, &sortie.pose.state, &sensor, footprint, sortie.t()) {
            // The planner is memoryless (each cycle reads only the state and the maps), so a new
            // one guided by the new map plans as the old one would have.
            let guide = guide_map(engine, &seen, bounds, reach, spacing);
            planner = self::planner(&vehicle, req, guide, &sortie.goal());
        }
        let safe = safe_map(engine, &seen, bounds, reach, spacing);
        let Some(next) = sortie.plan(&mut planner, &safe.field, traffic, cancel, engine.clock) else {
            break;
        };
        sortie.fly(&truth.world, traffic, next);
    }
    (sortie.finish(), planner.objective, seen)
}
