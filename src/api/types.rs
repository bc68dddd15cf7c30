//! Wire types of `api/openapi.yaml`: /v1/plan and /v1/simulate requests and replies, and scenario files.
//! Every optional field takes the paper's default (docs/planner.md); the core's own parameter structs
//! (`Vehicle`, `PlannerParams`, `Goal`, `ObstacleShape`) are the wire shapes, so names cannot drift.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::error::ApiError;
use crate::geo::Origin;
use crate::planner::{PlanStatus, PlannerParams};
use crate::rollout::Goal;
use crate::sim::Outcome;
use crate::vehicle::{State, Vehicle, Velocity};
use crate::world::{Bounds, ObstacleShape};

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Left out: no fence. `null` is refused, as the spec says (an object or nothing).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub bounds: Option<Bounds>,
}

/// One obstacle on the wire: its shape and, if it moves, its velocity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleSpec {
    #[serde(flatten)]
    pub shape: ObstacleShape,
    /// m/s, world frame `[north, east]`: the shape moves at this constant velocity from t = 0 (the
    /// plan request's state, or the start of a simulated flight). Left out: it stands still.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub velocity: Option<[f64; 2]>,
}

impl From<ObstacleShape> for ObstacleSpec {
    fn from(shape: ObstacleShape) -> Self {
        ObstacleSpec { shape, velocity: None }
    }
}

/// An optional field that, when present, must hold a value (not `null`).
fn present<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// A vehicle state on the wire. Its velocity may instead be given in the world frame as
/// `velocity_ned`: `[north, east, omega]` (m/s, m/s, rad/s), as LOCAL_POSITION_NED and ATTITUDE
/// report it; it is turned into the body frame by the state's heading when read.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StateWire")]
pub struct StateSpec {
    /// World position `[x, y]`, m.
    pub position: [f64; 2],
    /// rad, from north, clockwise.
    #[serde(default)]
    pub heading: f64,
    /// Body velocity `[vx, vy, omega]`.
    #[serde(default)]
    pub velocity: Velocity,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateWire {
    position: [f64; 2],
    #[serde(default)]
    heading: f64,
    #[serde(default)]
    velocity: Option<Velocity>,
    #[serde(default)]
    velocity_ned: Option<[f64; 3]>,
}

impl TryFrom<StateWire> for StateSpec {
    type Error = String;
    fn try_from(w: StateWire) -> Result<StateSpec, String> {
        let velocity = match (w.velocity, w.velocity_ned) {
            (Some(_), Some(_)) => {
                return Err("give velocity (body: vx, vy, omega) or velocity_ned (north, east, omega), not both".into());
            }
            (Some(v), None) => v,
            (None, Some([north, east, omega])) => {
                let (s, c) = w.heading.sin_cos();
                Velocity { vx: north * c + east * s, vy: -north * s + east * c, omega }
            }
            (None, None) => Velocity::ZERO,
        };
        Ok(StateSpec { position: w.position, heading: w.heading, velocity })
    }
}

impl From<&StateSpec> for State {
    fn from(s: &StateSpec) -> State {
        State {
            x: s.position[0],
            y: s.position[1],
            heading: crate::vehicle::wrap_angle(s.heading),
            velocity: s.velocity,
        }
    }
}

impl From<&State> for StateSpec {
    fn from(s: &State) -> StateSpec {
        StateSpec { position: [s.x, s.y], heading: s.heading, velocity: s.velocity }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    #[serde(default)]
    pub vehicle: Vehicle,
    #[serde(default)]
    pub planner: PlannerParams,
    /// The local frame's zero on the WGS84 ellipsoid. With it any position may be given as
    /// `{"lat", "lon"}` and the world may hold `geojson`; the reply gives `lat` and `lon` beside
    /// each position.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub origin: Option<Origin>,
    pub world: WorldSpec,
    pub state: StateSpec,
    pub goal: Goal,
    /// Waypoints flown through in order instead of one `goal` (which, left out, is the last of
    /// them): the vehicle passes each within its radius without stopping and is `reached` at the last.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub route: Vec<Goal>,
    /// Return every candidate with its terms.
    #[serde(default)]
    pub evaluation: bool,
    /// When the state was measured, seconds since the Unix epoch (UTC): echoed in the reply, so
    /// that a station can tell which state a command answers and drop a stale one.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub stamp: Option<f64>,
    /// Longest wait for a planning thread, s: a plan that cannot start within it is refused (504
    /// timeout) rather than answered late. Left out: three control periods (`3 * planner.dt`).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub deadline: Option<f64>,
}

impl PlanRequest {
    /// How long the plan may wait for a thread (see `deadline`).
    pub fn deadline(&self) -> f64 {
        // A dt that is not a positive number is refused by the plan itself, naming planner.dt.
        let periods = 3.0 * self.planner.dt;
        self.deadline.unwrap_or(if periods > 0.0 { periods } else { f64::INFINITY })
    }
}

pub fn default_max_time() -> f64 {
    300.0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    #[serde(default)]
    pub vehicle: Vehicle,
    #[serde(default)]
    pub planner: PlannerParams,
    /// The local frame's zero on the WGS84 ellipsoid. With it any position may be given as
    /// `{"lat", "lon"}` and the world may hold `geojson`; the reply gives `lat` and `lon` beside
    /// each position.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub origin: Option<Origin>,
    pub world: WorldSpec,
    pub start: StateSpec,
    pub goal: Goal,
    /// Waypoints flown through in order instead of one `goal` (which, left out, is the last of
    /// them): the vehicle passes each within its radius without stopping and is `reached` at the last.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub route: Vec<Goal>,
    /// Simulated-time budget, s.
    #[serde(default = "default_max_time")]
    pub max_time: f64,
}

impl SimulateRequest {
    /// The /v1/plan request for the first cycle of this flight.
    pub fn plan_at_start(&self) -> PlanRequest {
        PlanRequest {
            vehicle: self.vehicle.clone(),
            planner: self.planner.clone(),
            origin: self.origin,
            world: self.world.clone(),
            state: self.start,
            goal: self.goal,
            route: self.route.clone(),
            evaluation: false,
            stamp: None,
            deadline: None,
        }
    }
}

/// The waypoints a request flies to: its route, or its goal alone.
pub fn targets(route: &[Goal], goal: &Goal) -> Vec<Goal> {
    if route.is_empty() { vec![*goal] } else { route.to_vec() }
}

/// Most waypoints of one route.
pub const MAX_ROUTE: usize = 256;

/// A route given without `goal` has its last waypoint as the goal: filled in on the JSON, so that
/// every request has a destination (`{"route": [...]}` at the body, at a scenario's `request`, or
/// at each of a fleet's `vehicles`). Returns, for each goal filled, its path and its waypoint's
/// (`goal`, `route.3`), for errors to name what the client wrote; an empty route is refused.
pub(crate) fn goal_from_route(body: &mut serde_json::Value) -> Result<Vec<(String, String)>, ApiError> {
    use serde_json::Value;
    let mut filled = Vec::new();
    let mut fill = |v: &mut Value, at: String| -> Result<(), ApiError> {
        let Value::Object(fields) = v else { return Ok(()) };
        let Some(route) = fields.get("route").and_then(Value::as_array) else { return Ok(()) };
        if route.is_empty() {
            return Err(ApiError::invalid(format!("{at}route"), "a route has at least one waypoint"));
        }
        if !fields.contains_key("goal") {
            let last = route.len() - 1;
            fields.insert("goal".into(), route[last].clone());
            filled.push((format!("{at}goal"), format!("{at}route.{last}")));
        }
        Ok(())
    };
    fill(body, String::new())?;
    if let Some(r) = body.get_mut("request") {
        fill(r, "request.".into())?;
    }
    if let Some(Value::Array(members)) = body.get_mut("vehicles") {
        for (i, m) in members.iter_mut().enumerate() {
            fill(m, format!("vehicles.{i}."))?;
        }
    }
    Ok(filled)
}

/// A scenario file: a named /v1/simulate request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub request: SimulateRequest,
}

/// Term values by name (`heading`, `velocity`, `distance`, ...) and their weighted `total`.
pub type ScoreMap = BTreeMap<&'static str, f64>;

/// One objective kind as `GET /v1/objectives` lists it: its terms, in the order it adds them.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectiveEntry {
    pub objective: crate::objective::ObjectiveKind,
    pub terms: Vec<TermEntry>,
}

/// A term's name (its key in `planner.weights` and in scores) and its default weight.
#[derive(Clone, Debug, Serialize)]
pub struct TermEntry {
    pub name: &'static str,
    pub weight: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct PredictedPoint {
    pub t: f64,
    pub position: [f64; 2],
    /// Degrees, WGS84, when the request has an `origin`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    pub heading: f64,
    pub velocity: Velocity,
}

#[derive(Clone, Debug, Serialize)]
pub struct CandidateCounts {
    pub evaluated: usize,
    /// Candidates that passed the admissibility check. Without `evaluation`, the braking check runs in
    /// score order only until the first pass, so this counts the candidates clear over the horizon.
    pub admissible: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct EvaluationEntry {
    pub command: Velocity,
    pub admissible: bool,
    /// This rollout straightens out after its hold (the same command appears held as well).
    pub straightened: bool,
    /// Ranked behind every candidate that is not: the hold at rest where nothing moves
    /// (`fixed_point`), or the hybrid's side-step that would not arrive sooner (`side_step`).
    pub deferred: bool,
    #[serde(flatten)]
    pub score: ScoreMap,
}

#[derive(Clone, Debug, Serialize)]
pub struct PlanReply {
    pub command: Velocity,
    pub status: PlanStatus,
    pub score: ScoreMap,
    pub predicted: Vec<PredictedPoint>,
    pub candidates: CandidateCounts,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluation: Option<Vec<EvaluationEntry>>,
    /// With a route: the waypoint (its index) this command flies to, the first the state is not
    /// already within.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub waypoint: Option<usize>,
    /// The request's `stamp`, echoed: the state this command answers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stamp: Option<f64>,
    /// Until when the command holds, seconds since the Unix epoch (UTC): one control period
    /// (`planner.dt`) after the state it answers (its `stamp`, or when it was computed without
    /// one). Set by the service (HTTP and zenoh), as `computed_at`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub valid_until: Option<f64>,
    /// When the service computed the plan, seconds since the Unix epoch (UTC), and how long the
    /// request waited for a planning thread first, s. Set by the service (HTTP and zenoh).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub computed_at: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub queued: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct TrajectoryPoint {
    pub t: f64,
    pub position: [f64; 2],
    /// Degrees, WGS84, when the request has an `origin`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    pub heading: f64,
    pub velocity: Velocity,
    pub command: Velocity,
    /// Exact footprint clearance, m.
    pub clearance: f64,
    pub score: ScoreMap,
}

#[derive(Clone, Debug, Serialize)]
pub struct Percentiles {
    pub median: u64,
    pub p99: u64,
}

#[derive(Clone, Debug, Serialize)]
pub struct SimStats {
    pub steps: usize,
    pub plan_time_us: Percentiles,
    pub mean_speed: f64,
    pub max_speed: f64,
    pub max_lateral_speed: f64,
}

/// POST /v1/fleet: several vehicles flown side by side in one world, on one clock.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetRequest {
    /// The local frame's zero on the WGS84 ellipsoid. With it any position may be given as
    /// `{"lat", "lon"}` and the world may hold `geojson`; the reply gives `lat` and `lon` beside
    /// each position.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub origin: Option<Origin>,
    pub world: WorldSpec,
    pub vehicles: Vec<FleetMember>,
    /// Simulated-time budget, s (for every vehicle).
    #[serde(default = "default_max_time")]
    pub max_time: f64,
}

/// One vehicle of a fleet: what a /v1/simulate request says about it, minus the shared world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetMember {
    #[serde(default)]
    pub vehicle: Vehicle,
    #[serde(default)]
    pub planner: PlannerParams,
    pub start: StateSpec,
    pub goal: Goal,
    /// Waypoints flown through in order instead of one `goal` (which, left out, is the last of
    /// them): the vehicle passes each within its radius without stopping and is `reached` at the last.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub route: Vec<Goal>,
}

#[derive(Clone, Debug, Serialize)]
pub struct FleetReply {
    /// One flight per vehicle, in the request's order.
    pub vehicles: Vec<SimulateReply>,
    /// The closest two footprints came; absent for a fleet of one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closest_approach: Option<ApproachReply>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ApproachReply {
    /// Centre distance minus both footprint radii, m (negative: they touched).
    pub distance: f64,
    /// Indices of the two vehicles in `vehicles`.
    pub between: [usize; 2],
    /// When, s.
    pub t: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct SimulateReply {
    pub outcome: Outcome,
    pub time: f64,
    pub path_length: f64,
    pub min_clearance: f64,
    pub trajectory: Vec<TrajectoryPoint>,
    pub stats: SimStats,
    /// With a route: when each waypoint was passed, s, in order (the last is `time` if reached).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub passed: Option<Vec<f64>>,
    /// With `vehicle.sensor`: what the sensor saw, each return with the time it was first seen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seen: Option<Seen>,
}

/// The returns of a simulated range sensor: `points[k]` first seen at `t[k]` s.
#[derive(Clone, Debug, Serialize)]
pub struct Seen {
    pub points: Vec<[f64; 2]>,
    pub t: Vec<f64>,
}
