//! The JSON interface of `api/openapi.yaml` over the core: parse, validate, plan or fly, answer. HTTP, zenoh
//! and the command line all call [`Engine`]; none of them plans on its own.

mod cache;
pub mod error;
pub mod geojson;
pub mod located;
pub mod presets;
mod sensing;
pub mod types;
pub mod validate;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

pub use cache::{CacheStats, Map, MapCache};
pub use error::{ApiError, Code, parse, parse_about};
pub use types::*;

use crate::fleet;
use crate::objective::Objective;
use crate::planner::{Plan, Planner};
use crate::sim::{self, Budget};
use crate::vehicle::State;
use crate::world::{Announced, ClearanceField, Mover, Obstacle, Traffic, World};

/// What one request may cost. Every cap has a safe default and is configurable on `hdwa serve`.
#[derive(Clone, Debug)]
pub struct Limits {
    pub max_obstacles: usize,
    /// Most obstacles of one request that may move: each is queried exactly at every step of every
    /// rollout, so they cost per cycle what a static map costs once.
    pub max_moving_obstacles: usize,
    /// Most vehicles in one /v1/fleet request (each plans every cycle).
    pub max_fleet: usize,
    pub max_polygon_vertices: usize,
    /// Sensed obstacles: cells of all occupancy grids, rays of all scans, points of all point sets
    /// in one request (a 2000 x 2000 costmap, a dense lidar, a depth camera's cloud).
    pub max_grid_cells: usize,
    pub max_scan_rays: usize,
    pub max_points: usize,
    pub max_candidates: usize,
    pub max_rollout_steps: usize,
    pub max_sim_time: f64,
    pub max_sim_steps: usize,
    pub min_dt: f64,
    /// Longest control period, s, and longest horizon, s.
    pub max_dt: f64,
    pub max_horizon: f64,
    /// Model steps one planning cycle may take at most (rollouts plus braking checks, counted
    /// before the cycle starts), and rows its rollout tables may hold (32 bytes each).
    pub max_cycle_steps: f64,
    pub max_table_rows: f64,
    /// Largest clearance scale (m) a request may ask for; it sizes the field's reach.
    pub max_clearance_horizon: f64,
    /// Finest clearance-field spacing (m) a vehicle may ask for (`scaling::field_spacing`), and the
    /// most nodes one field may have.
    pub field_spacing: f64,
    pub field_nodes: usize,
    /// Memory for cached maps, bytes.
    pub cache_bytes: usize,
    /// Work one map's clearance field may take to build (edge-weighted distance evaluations;
    /// the narrow-passage map takes 3e6, this is a few seconds of one core).
    pub field_work: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_obstacles: 5_000,
            max_moving_obstacles: 32,
            max_fleet: 16,
            max_polygon_vertices: 512,
            max_grid_cells: 4_000_000,
            max_scan_rays: 10_000,
            max_points: 100_000,
            max_candidates: 40_000,
            max_rollout_steps: 200,
            max_sim_time: 1_200.0,
            max_sim_steps: 20_000,
            min_dt: 0.01,
            max_dt: 1.0,
            max_horizon: 60.0,
            max_cycle_steps: 3.0e7,
            max_table_rows: 2.0e6,
            max_clearance_horizon: 100.0,
            field_spacing: 0.02,
            field_nodes: 4_000_000,
            cache_bytes: 256 << 20,
            field_work: 3.0e8,
        }
    }
}

pub struct Engine {
    pub limits: Limits,
    cache: MapCache,
    /// Times the planning cycles of a simulation (the edge's choice: the wall clock by default).
    clock: sim::Clock,
}

impl Default for Engine {
    fn default() -> Self {
        Engine::new(Limits::default())
    }
}

impl Engine {
    pub fn new(limits: Limits) -> Self {
        let cache = MapCache::new(limits.cache_bytes);
        Engine { limits, cache, clock: sim::wall_clock }
    }

    /// The same engine timing its simulations with `clock` ([`sim::no_clock`]: replies that are
    /// the same bytes on every run).
    pub fn with_clock(self, clock: sim::Clock) -> Self {
        Engine { clock, ..self }
    }

    pub fn cache_stats(&self) -> CacheStats {
        self.cache.stats()
    }

    /// The map for a world, from the cache or built. The field reaches as far as `reach` metres, at
    /// a spacing of `spacing` metres or the finest the limits allow.
    pub fn map(&self, spec: &WorldSpec, reach: f64, spacing: f64) -> Result<Arc<Map>, ApiError> {
        let spacing = spacing.max(self.limits.field_spacing);
        validate::world(spec, &self.limits)?;
        let reach = field_reach(reach);
        // Moving obstacles are not part of the map: they are elsewhere on every request.
        let mut key = cache::world_key(spec.obstacles.iter(), spec.bounds.as_ref());
        key.extend_from_slice(&reach.to_le_bytes());
        key.extend_from_slice(&spacing.to_le_bytes());
        let limits = &self.limits;
        self.cache.get_or_build(key, || {
            let mut obstacles = Vec::with_capacity(spec.obstacles.len());
            for (i, o) in spec.obstacles.iter().enumerate().filter(|(_, o)| o.velocity.is_none()) {
                obstacles.push(Obstacle::new(o.shape.clone()).map_err(|e| ApiError::invalid(format!("world.obstacles.{i}"), e))?);
            }
            let world = World::new(obstacles, spec.bounds);
            let cost = ClearanceField::build_cost(&world, reach, spacing, limits.field_nodes);
            if cost > limits.field_work {
                return Err(ApiError::too_large(
                    "world.obstacles",
                    format!("the obstacles are too large or intricate for one map ({cost:.1e} distance evaluations, over the cap of {:.1e}): split the map or simplify the shapes", limits.field_work),
                ));
            }
            let field = if spec.obstacles.iter().any(|o| o.shape.is_sensed()) {
                self.drawn_map(spec, &world, reach, spacing)
                    .field
                    .clone()
                    .with_sensed(&world, spacing, limits.field_nodes)
                    .expect("the drawn map is laid out for this world")
            } else {
                ClearanceField::build(&world, reach, spacing, limits.field_nodes)
            };
            Ok(Map::new(world, field))
        })
    }

    /// The map of `world`'s bounds and drawn shapes alone, on the nodes `world`'s own field takes,
    /// held like any map: a ground station that sends a new scan or costmap each cycle with the same
    /// drawn shapes and fence pays for those once, and each cycle only for what its sensors add.
    fn drawn_map(&self, spec: &WorldSpec, world: &World, reach: f64, spacing: f64) -> Arc<Map> {
        let nodes = ClearanceField::layout(world, reach, spacing, self.limits.field_nodes);
        let mut key = b"drawn ".to_vec();
        key.extend(cache::world_key(spec.obstacles.iter().filter(|o| !o.shape.is_sensed()), spec.bounds.as_ref()));
        for v in [reach, nodes.min[0], nodes.min[1], nodes.h] {
            key.extend_from_slice(&v.to_le_bytes());
        }
        key.extend_from_slice(&(nodes.nx as u64).to_le_bytes());
        key.extend_from_slice(&(nodes.ny as u64).to_le_bytes());
        let map = self.cache.get_or_build(key, || {
            let obstacles = world.obstacles.iter().filter(|o| o.sensed().is_none()).cloned().collect();
            let world = World::new(obstacles, world.bounds);
            let field = ClearanceField::drawn(&world, nodes, reach);
            Ok(Map::new(world, field))
        });
        map.expect("building a drawn map cannot fail")
    }

    /// What of a stream context can be checked without building its map: the vehicle, the planner
    /// settings against it, and the world's shapes and caps.
    pub fn check_context(
        &self,
        vehicle: &crate::vehicle::Vehicle,
        planner: &crate::planner::PlannerParams,
        world: Option<&WorldSpec>,
    ) -> Result<(), ApiError> {
        validate::vehicle(vehicle)?;
        validate::planner(planner, vehicle, &self.limits)?;
        let Some(world) = world else { return Ok(()) };
        validate::world(world, &self.limits)?;
        // A stored world is planned against for every later state, each at its own time; a moving
        // obstacle given once would start over from where it was given at each of them.
        if let Some(i) = world.obstacles.iter().position(|o| o.velocity.is_some()) {
            return Err(ApiError::invalid(
                format!("world.obstacles.{i}.velocity"),
                "moving obstacles are not taken in a stream context (they would restart at every state); send them with each plan (HTTP /v1/plan or the zenoh plan queryable)",
            ));
        }
        Ok(())
    }

    fn prepare(
        &self,
        vehicle: &crate::vehicle::Vehicle,
        planner: &crate::planner::PlannerParams,
        world: &WorldSpec,
    ) -> Result<(Arc<Map>, Traffic), ApiError> {
        validate::vehicle(vehicle)?;
        validate::planner(planner, vehicle, &self.limits)?;
        let map = self.map(
            world,
            planner.clearance_horizon(vehicle) + vehicle.keep_out(),
            crate::scaling::field_spacing(vehicle),
        )?;
        Ok((map, traffic(world)?))
    }

    /// POST /v1/plan.
    pub fn plan(&self, req: &PlanRequest) -> Result<PlanReply, ApiError> {
        self.plan_among(req, Vec::new()).map(|(reply, _)| reply)
    }

    /// What of a plan request the service checks before it queues the plan: its `stamp` and its
    /// `deadline` (a number of seconds, at most the service's own deadline `cap`).
    pub fn check_timing(req: &PlanRequest, cap: f64) -> Result<f64, ApiError> {
        if let Some(stamp) = req.stamp
            && (!stamp.is_finite() || stamp < 0.0)
        {
            return Err(ApiError::invalid("stamp", "must be seconds since the Unix epoch, 0 or more"));
        }
        if let Some(d) = req.deadline {
            // Under the shortest control period the service plans for, a deadline would refuse
            // plans that merely took their turn.
            if !(d.is_finite() && d >= MIN_DEADLINE && d <= cap) {
                return Err(ApiError::invalid(
                    "deadline",
                    format!(
                        "must be a number of seconds from {MIN_DEADLINE} to {cap} (the service's deadline), got {d}"
                    ),
                ));
            }
        }
        // The default follows planner.dt, which the plan itself validates.
        Ok(req.deadline())
    }

    /// One plan among other vehicles' announced paths (`others`, on the clock of the request's
    /// state), as the zenoh stream plans a fleet: the reply, and the vehicle's own intent (where it
    /// will be if it flies the command for one period and then brakes, one point per `dt`). The
    /// others do not count against the start: a stale path over the vehicle is planned around
    /// (at worst, the stop command), not refused.
    pub fn plan_among(
        &self,
        req: &PlanRequest,
        others: Vec<Announced>,
    ) -> Result<(PlanReply, Vec<(f64, f64)>), ApiError> {
        let (map, mut traffic) = self.prepare(&req.vehicle, &req.planner, &req.world)?;
        validate::state("state", &req.state, &req.vehicle, &map.world, &traffic)?;
        validate::targets(&req.goal, &req.route, &map.world)?;
        traffic.announced = others;
        // Along a route, the first waypoint the state is not already within.
        let route = targets(&req.route, &req.goal);
        let [x, y] = req.state.position;
        let k = route.iter().position(|w| w.distance(x, y) > w.radius).unwrap_or(route.len() - 1);
        let goal = crate::rollout::leg(&route, k);
        let mut planner = planner_for(&req.vehicle, &req.planner, &map, &goal);
        let mut plan = planner.plan_among(&State::from(&req.state), &goal, &map.field, &traffic, 0.0, req.evaluation);
        let intent = std::mem::take(&mut plan.intent);
        let mut reply = plan_reply(&planner.objective, plan);
        reply.stamp = req.stamp;
        reply.waypoint = (!req.route.is_empty()).then_some(k);
        if let Some(o) = req.origin {
            located::locate_plan(&mut reply, o);
        }
        Ok((reply, intent))
    }

    /// POST /v1/simulate. `cancel` ends the flight early (client gone, deadline).
    pub fn simulate(&self, req: &SimulateRequest, cancel: Option<&AtomicBool>) -> Result<SimulateReply, ApiError> {
        let mut reply = self.fly(req, cancel)?;
        if req.route.is_empty() {
            reply.passed = None;
        }
        if let Some(o) = req.origin {
            located::locate_flight(&mut reply, o);
        }
        Ok(reply)
    }

    fn fly(&self, req: &SimulateRequest, cancel: Option<&AtomicBool>) -> Result<SimulateReply, ApiError> {
        let (map, traffic) = self.prepare(&req.vehicle, &req.planner, &req.world)?;
        validate::state("start", &req.start, &req.vehicle, &map.world, &traffic)?;
        validate::targets(&req.goal, &req.route, &map.world)?;
        validate::max_time(req.max_time, req.planner.dt, &self.limits)?;
        if let Some(sensor) = req.vehicle.sensor {
            let work = sensing::work(req, &sensor);
            if work > sensing::MAX_SENSED_WORK {
                return Err(ApiError::too_large(
                    "vehicle.sensor",
                    format!(
                        "a flight on what the sensor sees rebuilds its maps every cycle: {work:.1e} node visits for max_time / dt cycles, over the cap of {:.1e}: shorten max_time, raise planner.dt or use fewer rays",
                        sensing::MAX_SENSED_WORK
                    ),
                ));
            }
            let (flight, objective, seen) = sensing::fly(self, req, &map, &traffic, sensor, cancel);
            let mut reply = simulate_reply(&objective, &flight);
            reply.seen = Some(Seen { points: seen.points, t: seen.t.into_iter().map(seconds).collect() });
            return Ok(reply);
        }
        let route = targets(&req.route, &req.goal);
        let mut planner = planner_for(&req.vehicle, &req.planner, &map, &crate::rollout::leg(&route, 0));
        let flight = sim::simulate(
            &mut planner,
            &map.world,
            &map.field,
            &traffic,
            &State::from(&req.start),
            &route,
            Budget::for_vehicle(req.max_time, &req.vehicle),
            cancel,
            self.clock,
        );
        Ok(simulate_reply(&planner.objective, &flight))
    }
}

impl Engine {
    /// POST /v1/fleet. Each vehicle is checked as a /v1/simulate request would be (fields named
    /// under `vehicles.N`); all plan at one `dt`, the fleet's clock; starts may not overlap.
    pub fn fleet(&self, req: &FleetRequest, cancel: Option<&AtomicBool>) -> Result<FleetReply, ApiError> {
        let n = req.vehicles.len();
        if n == 0 {
            return Err(ApiError::invalid("vehicles", "a fleet needs at least one vehicle"));
        }
        if n > self.limits.max_fleet {
            return Err(ApiError::too_large(
                "vehicles",
                format!("{n} vehicles, over the cap of {}", self.limits.max_fleet),
            ));
        }
        validate::world(&req.world, &self.limits)?;
        let dt = req.vehicles[0].planner.dt;
        let mut maps = Vec::with_capacity(n);
        // The world's moving obstacles, the same for every vehicle.
        let mut moving = Traffic::default();
        for (i, m) in req.vehicles.iter().enumerate() {
            let under = |e: ApiError| within(&format!("vehicles.{i}"), e);
            if m.vehicle.sensor.is_some() {
                return Err(ApiError::invalid(
                    format!("vehicles.{i}.vehicle.sensor"),
                    "a simulated range sensor flies in /v1/simulate and the suite; a fleet's vehicles are handed the whole map",
                ));
            }
            let (map, traffic) = self.prepare(&m.vehicle, &m.planner, &req.world).map_err(under)?;
            validate::state("start", &m.start, &m.vehicle, &map.world, &traffic).map_err(under)?;
            validate::targets(&m.goal, &m.route, &map.world).map_err(under)?;
            validate::max_time(req.max_time, m.planner.dt, &self.limits)?;
            if m.planner.dt != dt {
                return Err(ApiError::invalid(
                    format!("vehicles.{i}.planner.dt"),
                    format!("every vehicle of a fleet plans at the same dt (the fleet's clock): vehicles.0 has {dt} s"),
                ));
            }
            for (j, o) in req.vehicles[..i].iter().enumerate() {
                let gap = (m.start.position[0] - o.start.position[0]).hypot(m.start.position[1] - o.start.position[1])
                    - m.vehicle.reach()
                    - o.vehicle.reach();
                if gap <= 0.0 {
                    return Err(ApiError::invalid(
                        format!("vehicles.{i}.start.position"),
                        format!("the footprint overlaps that of vehicles.{j} (gap {gap:.2} m)"),
                    ));
                }
            }
            maps.push(map);
            moving = traffic;
        }
        let mut members: Vec<fleet::Member> = req
            .vehicles
            .iter()
            .zip(&maps)
            .map(|(m, map)| fleet::Member {
                planner: planner_for(&m.vehicle, &m.planner, map, &crate::rollout::leg(&targets(&m.route, &m.goal), 0)),
                world: &map.world,
                field: &map.field,
                start: State::from(&m.start),
                route: targets(&m.route, &m.goal),
                budget: Budget::for_vehicle(req.max_time, &m.vehicle),
            })
            .collect();
        let flown = fleet::simulate_fleet(&mut members, &moving, cancel, self.clock);
        let mut reply = FleetReply {
            vehicles: members
                .iter()
                .zip(&flown.flights)
                .map(|(m, f)| simulate_reply(&m.planner.objective, f))
                .collect(),
            closest_approach: flown.closest.map(|c| ApproachReply {
                distance: c.distance.min(MAX_REPORTED_CLEARANCE),
                between: c.between,
                t: seconds(c.t),
            }),
        };
        for (f, m) in reply.vehicles.iter_mut().zip(&req.vehicles) {
            if m.route.is_empty() {
                f.passed = None;
            }
            if let Some(o) = req.origin {
                located::locate_flight(f, o);
            }
        }
        Ok(reply)
    }
}

/// The same error with its field under `prefix` (`vehicles.2` + `planner.dt`); the shared world's
/// fields stay as they are.
fn within(prefix: &str, mut e: ApiError) -> ApiError {
    e.field = match e.field.take() {
        Some(f) if f == "world" || f.starts_with("world.") => Some(f),
        Some(f) => Some(format!("{prefix}.{f}")),
        None => Some(prefix.to_string()),
    };
    e
}

/// The moving obstacles of a world (already validated), at their t = 0 positions.
fn traffic(world: &WorldSpec) -> Result<Traffic, ApiError> {
    let mut movers = Vec::new();
    for (i, o) in world.obstacles.iter().enumerate() {
        if let Some(velocity) = o.velocity {
            let obstacle =
                Obstacle::new(o.shape.clone()).map_err(|e| ApiError::invalid(format!("world.obstacles.{i}"), e))?;
            movers.push(Mover { obstacle, velocity });
        }
    }
    Ok(Traffic::new(movers))
}

/// Shortest plan deadline a request may give, s: the shortest `planner.dt`.
pub const MIN_DEADLINE: f64 = 0.01;

/// The clearance field's reach (m) for a wanted one: rounded up to whole 2 m, so that nearby
/// settings share one map. A new map's cost grows with the square of it (each drawn shape is
/// splatted over the nodes within the reach), so it is no larger than that.
fn field_reach(reach: f64) -> f64 {
    (reach.max(2.0) / 2.0).ceil() * 2.0
}

/// Clearances are reported up to this many metres: a map with no obstacle and no bounds is this
/// clear everywhere (JSON has no infinity).
pub const MAX_REPORTED_CLEARANCE: f64 = 1.0e6;

/// A planner for one request; the `navigation` objective gets the map's cost-to-go to the goal,
/// and to each waypoint of a route as the flight turns to it.
pub fn planner_for(
    vehicle: &crate::vehicle::Vehicle,
    params: &crate::planner::PlannerParams,
    map: &Arc<Map>,
    goal: &crate::rollout::Goal,
) -> Planner {
    let wanted = crate::objective::composition(params.objective).navigation;
    let (map, radius, margin) = (map.clone(), guide_radius(vehicle, params.mode), params.clearance_scale(vehicle));
    let spacing = crate::scaling::navigation_spacing(vehicle);
    let guide: crate::planner::Guide = Arc::new(move |goal: &crate::rollout::Goal| {
        wanted.then(|| map.navigation(goal.position, radius, margin, spacing))
    });
    let mut planner = Planner::with_navigation(vehicle, params, None).guided(guide);
    planner.aim(goal);
    planner
}

/// The disc the navigation function routes (m): the keep-out disc, or for an outline flown nose
/// first (the modes that turn) half the lane it sweeps flying straight, plus the margin. The
/// guidance may then lead into a gap the outline passes only lined up with it; the rollouts and
/// the braking check measure the outline itself, so that costs progress at worst, never safety.
fn guide_radius(vehicle: &crate::vehicle::Vehicle, mode: crate::window::Mode) -> f64 {
    match (&vehicle.footprint, mode) {
        (Some(o), crate::window::Mode::Nonholonomic | crate::window::Mode::Hybrid) => o.half_width() + vehicle.margin,
        _ => vehicle.keep_out(),
    }
}

/// GET /v1/objectives: the registry (`objective::COMPOSITIONS`), so that a client learns the term
/// names and default weights from the service instead of copying them.
pub fn objectives() -> Vec<ObjectiveEntry> {
    crate::objective::COMPOSITIONS
        .iter()
        .map(|c| ObjectiveEntry {
            objective: c.kind,
            terms: c.terms.iter().map(|t| TermEntry { name: t.name, weight: t.weight }).collect(),
        })
        .collect()
}

fn score_map(objective: &Objective, terms: &[f64], total: f64) -> ScoreMap {
    let mut m: ScoreMap = objective.names().zip(terms.iter().copied()).collect();
    m.insert("total", total);
    m
}

pub fn plan_reply(objective: &Objective, plan: Plan) -> PlanReply {
    PlanReply {
        command: plan.command,
        status: plan.status,
        score: score_map(objective, &plan.score.terms, plan.score.total),
        predicted: plan
            .predicted
            .iter()
            .map(|(t, s)| PredictedPoint {
                t: seconds(*t),
                position: [s.x, s.y],
                lat: None,
                lon: None,
                heading: s.heading,
                velocity: s.velocity,
            })
            .collect(),
        candidates: CandidateCounts { evaluated: plan.evaluated, admissible: plan.admissible },
        evaluation: plan.evaluation.map(|all| {
            all.iter()
                .map(|e| EvaluationEntry {
                    command: e.command,
                    admissible: e.admissible,
                    straightened: e.straightened,
                    deferred: e.score.deferred,
                    score: score_map(objective, &e.score.terms, e.score.total),
                })
                .collect()
        }),
        waypoint: None,
        valid_until: None,
        stamp: None,
        computed_at: None,
        queued: None,
    }
}

/// A time (s) for a reply: a step count times `dt` carries float noise (46 x 0.2 is
/// 9.200000000000001); to the nanosecond it reads as the decimal it is.
fn seconds(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

pub fn simulate_reply(objective: &Objective, f: &sim::Flight) -> SimulateReply {
    let (median, p99) = f.plan_time_us();
    SimulateReply {
        outcome: f.outcome,
        time: seconds(f.time),
        path_length: f.path_length,
        min_clearance: f.min_clearance.min(MAX_REPORTED_CLEARANCE),
        trajectory: f
            .steps
            .iter()
            .map(|s| TrajectoryPoint {
                t: seconds(s.t),
                position: [s.state.x, s.state.y],
                lat: None,
                lon: None,
                heading: s.state.heading,
                velocity: s.state.velocity,
                command: s.command,
                clearance: s.clearance.min(MAX_REPORTED_CLEARANCE),
                score: score_map(objective, &s.terms, s.total),
            })
            .collect(),
        stats: SimStats {
            steps: f.steps.len(),
            plan_time_us: Percentiles { median, p99 },
            mean_speed: f.mean_speed(),
            max_speed: f.top_speed(),
            max_lateral_speed: f.max_lateral_speed(),
        },
        passed: Some(f.passed.iter().copied().map(seconds).collect()),
        seen: None,
    }
}
