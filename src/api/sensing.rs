//! A simulated flight whose map is what its range sensor has seen (`vehicle.sensor`): at every cycle
//! the sensor casts its rays from where the vehicle is against the true map, the returns join what
//! was seen before, and the planner plans on a map of those returns alone (with the bounds, which
//! a vehicle knows). Contact is refereed against the true map, as in every flight.

use std::collections::HashMap;
use std::sync::atomic::AtomicBool;

use super::{Engine, Map, SimulateRequest, planner_for};
use crate::objective::Objective;
use crate::planner::Planner;
use crate::sim::{Budget, Flight, Sortie};
use crate::vehicle::{RangeSensor, State};
use crate::world::raycast::first_hit;
use crate::world::{ClearanceField, Obstacle, ObstacleShape, Traffic, World};

/// The returns seen so far, one per cell of a grid as fine as the clearance field's half spacing
/// (the first return in a cell stands for it: more in one cell would add nothing the field shows),
/// each with the time it was first seen.
pub struct Seen {
    cell: f64,
    index: HashMap<(i64, i64), usize>,
    pub points: Vec<[f64; 2]>,
    pub t: Vec<f64>,
}

impl Seen {
    fn new(cell: f64) -> Self {
        Seen { cell, index: HashMap::new(), points: Vec::new(), t: Vec::new() }
    }

    /// Casts every ray of `sensor` from `state` at time `t`; whether anything new was seen.
    fn look(&mut self, world: &World, state: &State, sensor: &RangeSensor, t: f64) -> bool {
        let before = self.points.len();
        for k in 0..sensor.rays {
            let angle = state.heading - sensor.fov / 2.0 + sensor.fov * (k as f64 + 0.5) / sensor.rays as f64;
            let Some(p) = first_hit(world, [state.x, state.y], angle, sensor.range) else { continue };
            let key = ((p[0] / self.cell).floor() as i64, (p[1] / self.cell).floor() as i64);
            if let std::collections::hash_map::Entry::Vacant(e) = self.index.entry(key) {
                e.insert(self.points.len());
                self.points.push(p);
                self.t.push(t);
            }
        }
        self.points.len() > before
    }
}

/// What the planner knows: the returns as one point set, and the true bounds.
fn known_map(engine: &Engine, seen: &Seen, bounds: Option<crate::world::Bounds>, reach: f64, spacing: f64) -> Map {
    let points = Obstacle::new(ObstacleShape::Points { points: seen.points.clone() }).expect("a point set always builds");
    let world = World::new(vec![points], bounds);
    let field = ClearanceField::build(&world, reach, spacing, engine.limits.field_nodes);
    Map::new(world, field)
}

/// Flies `req` with `sensor`, refereed against `truth`: the flight, the objective it was scored
/// with (for the reply's term names) and what the sensor saw.
pub fn fly(engine: &Engine, req: &SimulateRequest, truth: &Map, traffic: &Traffic, sensor: RangeSensor, cancel: Option<&AtomicBool>) -> (Flight, Objective, Seen) {
    let spacing = crate::scaling::field_spacing(&req.vehicle).max(engine.limits.field_spacing);
    let reach = super::field_reach(req.planner.clearance_horizon(&req.vehicle) + req.vehicle.radius);
    let mut seen = Seen::new(spacing / 2.0);
    let start = State::from(&req.start);
    seen.look(&truth.world, &start, &sensor, 0.0);
    let mut map = known_map(engine, &seen, truth.world.bounds, reach, spacing);
    let mut planner: Planner = planner_for(&req.vehicle, &req.planner, &map, &req.goal);
    let mut sortie = Sortie::new(&planner, &truth.world, traffic, &start, Budget::for_vehicle(req.max_time, &req.vehicle));
    loop {
        if seen.look(&truth.world, &sortie.pose.state, &sensor, sortie.t()) {
            map = known_map(engine, &seen, truth.world.bounds, reach, spacing);
            // The planner is memoryless (each cycle reads only the state and the map), so a new
            // one on the new map plans as the old one would have.
            planner = planner_for(&req.vehicle, &req.planner, &map, &req.goal);
        }
        let Some(next) = sortie.plan(&mut planner, &req.goal, &map.field, traffic, cancel, engine.clock) else { break };
        sortie.fly(&truth.world, traffic, &req.goal, next);
    }
    (sortie.finish(), planner.objective, seen)
}
