//! The vehicle context store behind the zenoh stream, with no transport in it: which vehicles are
//! known and what context each has, the rules a state must pass to be planned, one plan in flight
//! per vehicle with a single pending slot, and the newest answer heard. The zenoh adapter
//! (`zenoh/stream.rs`) parses, asks who owns a vehicle, runs the plans and publishes; every
//! decision is taken here, against a clock the caller passes in.
//!
//! The rules, in the order they are applied to a state (api/zenoh.md, "Streaming control"):
//! 1. a `stamp` farther than `max_age` from now is refused (`stamp`);
//! 2. a new vehicle past `max_vehicles` live ones is refused (`overloaded`);
//! 3. a `seq` not newer than the newest taken is refused (`seq`), unless the message carries
//!    world and goal (a ground station starting over);
//! 4. a world that would take the store past `context_bytes` is refused (`world`, too large);
//! 5. the context parts are stored (they were checked by the caller, with the engine);
//! 6. for the owner only: a vehicle without world or goal is refused naming them, a state that
//!    assumes another `context` version is refused (`context`), and otherwise the state is planned
//!    at once or waits in the pending slot, replacing what waited there.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::intents::{self, Heard};
use super::zenoh::messages::{StateMessage, world_bytes};
use crate::api::{ApiError, Code, StateSpec, WorldSpec};
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::vehicle::{Vehicle, braking_distance_bound};

/// The store's bounds.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    pub max_vehicles: usize,
    /// A vehicle silent this long is forgotten.
    pub ttl: Duration,
    /// A stamped state farther than this from now is not planned.
    pub max_age: Duration,
    /// Most bytes of worlds held over all vehicles.
    pub context_bytes: usize,
}

/// One state to plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    pub state: StateSpec,
    pub seq: Option<u64>,
    pub stamp: Option<f64>,
    /// When the state holds, Unix seconds: its stamp, or when it was heard (the clock of the
    /// vehicle's intent).
    pub t: f64,
}

/// What a plan needs besides the state.
#[derive(Clone, Debug)]
pub struct Context {
    pub origin: Option<crate::geo::Origin>,
    /// The route's waypoints not yet passed (empty: the goal alone), and how many were.
    pub route: Vec<Goal>,
    pub passed: usize,
    pub world: Arc<WorldSpec>,
    pub goal: Goal,
    pub vehicle: Vehicle,
    pub planner: PlannerParams,
    /// The client's version of this context, echoed in the command.
    pub version: Option<u64>,
}

/// What became of a filed state.
#[derive(Debug, PartialEq)]
pub enum Filed {
    /// Not planned; the owner answers with this error.
    Refused(ApiError),
    /// The context was kept; another instance owns the vehicle.
    Kept,
    /// Plan this now (the vehicle is marked busy until [`Store::finish`]).
    Plan(Job),
    /// A plan is in flight; this state waits in the pending slot (`replaced`: it pushed out an
    /// older waiting one).
    Waiting { replaced: bool },
}

struct Entry {
    origin: Option<crate::geo::Origin>,
    route: Vec<Goal>,
    passed: usize,
    world: Option<Arc<WorldSpec>>,
    world_bytes: usize,
    goal: Option<Goal>,
    vehicle: Vehicle,
    planner: PlannerParams,
    version: Option<u64>,
    last_seen: Instant,
    busy: bool,
    pending: Option<Job>,
    newest_seq: Option<u64>,
    newest_answered: Option<u64>,
    /// The newest state taken, and when it holds (Unix seconds), owned or not: where the others
    /// expect this vehicle before it has announced an intent.
    latest: Option<(StateSpec, f64)>,
}

impl Entry {
    fn new(now: Instant) -> Self {
        Entry {
            origin: None,
            route: Vec::new(),
            passed: 0,
            world: None,
            world_bytes: 0,
            goal: None,
            vehicle: Vehicle::default(),
            planner: PlannerParams::default(),
            version: None,
            last_seen: now,
            busy: false,
            pending: None,
            newest_seq: None,
            newest_answered: None,
            latest: None,
        }
    }
}

/// Every vehicle heard, and the world bytes they hold together.
pub struct Store {
    bounds: Bounds,
    map: HashMap<String, Entry>,
    bytes: usize,
}

/// The refusal of a state stamped `stamp` (Unix seconds) when the clock reads `now` (Unix
/// seconds), if it is farther than `max_age` from now.
pub fn too_old(stamp: Option<f64>, now: f64, max_age: Duration) -> Option<ApiError> {
    let age = now - stamp?;
    let max = max_age.as_secs_f64();
    if age.abs() <= max {
        return None;
    }
    let when = if age > 0.0 { format!("{age:.3} s ago") } else { format!("{:.3} s in the future", -age) };
    Some(ApiError::invalid(
        "stamp",
        format!(
            "the state was stamped {when}, past the maximum age of {max} s: send fresh states, from a synchronised clock"
        ),
    ))
}

impl Store {
    pub fn new(bounds: Bounds) -> Self {
        Store { bounds: Bounds { max_vehicles: bounds.max_vehicles.max(1), ..bounds }, map: HashMap::new(), bytes: 0 }
    }

    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    pub fn vehicles(&self) -> usize {
        self.map.len()
    }

    /// Bytes of worlds held.
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    /// The vehicle and planner a message's context parts would be checked against: its own, else
    /// the stored ones, else the defaults.
    /// The origin vehicle `id`'s context holds, for the latitudes and longitudes of its states.
    pub fn origin(&self, id: &str) -> Option<crate::geo::Origin> {
        self.map.get(id)?.origin
    }

    pub fn check_basis(&self, id: &str, msg: &StateMessage) -> (Vehicle, PlannerParams) {
        let stored = self.map.get(id);
        let vehicle = msg.vehicle.clone().or_else(|| stored.map(|e| e.vehicle.clone())).unwrap_or_default();
        let planner = msg.planner.clone().or_else(|| stored.map(|e| e.planner.clone())).unwrap_or_default();
        (vehicle, planner)
    }

    /// Forget vehicles quiet for the ttl, except those with a plan in flight.
    pub fn expire(&mut self, now: Instant) {
        let (ttl, mut freed) = (self.bounds.ttl, 0);
        self.map.retain(|_, e| {
            let keep = e.busy || now.duration_since(e.last_seen) < ttl;
            if !keep {
                freed += e.world_bytes;
            }
            keep
        });
        self.bytes -= freed;
    }

    /// Apply the rules to a state whose context parts the caller has already checked. `now` is the
    /// monotonic clock, `unix_now` the wall clock (seconds) the stamps are read against.
    pub fn file(&mut self, id: &str, msg: StateMessage, owns: bool, now: Instant, unix_now: f64) -> Filed {
        if let Some(e) = too_old(msg.stamp, unix_now, self.bounds.max_age) {
            return Filed::Refused(e);
        }
        if !self.map.contains_key(id) {
            if self.map.len() >= self.bounds.max_vehicles {
                self.expire(now);
            }
            if self.map.len() >= self.bounds.max_vehicles {
                let text = format!(
                    "this instance already tracks {} vehicles: retry when one goes quiet",
                    self.bounds.max_vehicles
                );
                return Filed::Refused(ApiError::new(Code::Overloaded, text));
            }
            self.map.insert(id.to_string(), Entry::new(now));
        }
        let e = self.map.get_mut(id).expect("inserted above");
        let restart = msg.world.is_some() && msg.goal.is_some();
        if let (Some(seq), Some(newest), false) = (msg.seq, e.newest_seq, restart)
            && seq <= newest
        {
            let text = format!(
                "seq {seq} is not newer than {newest}, the newest state taken for vehicle `{id}`: \
                 states must carry increasing seq (send world and goal with a state to start over)"
            );
            return Filed::Refused(ApiError::invalid("seq", text));
        }
        // The stored world's metres are about the stored origin: a new origin comes with its world.
        if msg.origin.is_some() && msg.origin != e.origin && msg.world.is_none() && e.world.is_some() {
            let text = format!(
                "vehicle `{id}`'s stored world is in metres about another origin: send the world again with the new origin"
            );
            return Filed::Refused(ApiError::invalid("origin", text));
        }
        // A sensed update replaces the sensed part of the world stored (or sent with it).
        let msg = match msg.sensed.clone() {
            None => msg,
            Some(sensed) => {
                let Some(base) = msg.world.clone().or_else(|| e.world.as_deref().cloned()) else {
                    let text =
                        format!("no world known for vehicle `{id}` to update with `sensed`: send world and goal first");
                    return Filed::Refused(ApiError::invalid("world", text));
                };
                let obstacles = base.obstacles.into_iter().filter(|o| !o.shape.is_sensed()).chain(sensed).collect();
                StateMessage { world: Some(WorldSpec { obstacles, bounds: base.bounds }), sensed: None, ..msg }
            }
        };
        // A grid update patches the grid of the world stored (or sent, or just updated).
        let msg = match msg.grid_update.clone() {
            None => msg,
            Some(update) => {
                let Some(mut world) = msg.world.clone().or_else(|| e.world.as_deref().cloned()) else {
                    let text = format!(
                        "no world known for vehicle `{id}` to update with `grid_update`: send world and goal first"
                    );
                    return Filed::Refused(ApiError::invalid("world", text));
                };
                if let Err(e) = update.apply(&mut world) {
                    return Filed::Refused(e);
                }
                StateMessage { world: Some(world), grid_update: None, ..msg }
            }
        };
        let new_bytes = msg.world.as_ref().map(world_bytes);
        if let Some(n) = new_bytes {
            let total = self.bytes - e.world_bytes + n;
            if total > self.bounds.context_bytes {
                let text = format!(
                    "the world needs {n} bytes and the context store holds {} of its {} for the fleet: \
                     send a smaller world, or raise --zenoh-context-mib",
                    total - n,
                    self.bounds.context_bytes
                );
                return Filed::Refused(ApiError::too_large("world", text));
            }
            self.bytes = total;
        }
        if restart && msg.seq.is_some() && e.newest_answered >= msg.seq {
            // The ground station counts from the start again: so do the answers.
            e.newest_answered = None;
        }
        if msg.seq.is_some() {
            e.newest_seq = msg.seq;
        }
        e.last_seen = now;
        let sets_context = msg.sets_context();
        if sets_context {
            e.version = msg.context;
        }
        if let (Some(w), Some(n)) = (msg.world, new_bytes) {
            e.world = Some(Arc::new(w));
            e.world_bytes = n;
        }
        if let Some(g) = msg.goal {
            e.goal = Some(g);
            // A goal alone ends the route; a route starts over at its first waypoint.
            e.route = msg.route.clone().unwrap_or_default();
            e.passed = 0;
        }
        if msg.origin.is_some() {
            e.origin = msg.origin;
        }
        if let Some(v) = msg.vehicle {
            e.vehicle = v;
        }
        if let Some(p) = msg.planner {
            e.planner = p;
        }
        let t = msg.stamp.unwrap_or(unix_now);
        // Waypoints are passed where a state comes within their radius, or the way from the
        // state before it crosses the disc.
        let [x, y] = msg.state.position;
        let before = e.latest.map_or([x, y], |(s, _)| s.position);
        while e.passed + 1 < e.route.len() {
            let w = &e.route[e.passed];
            if crate::sim::entry((before[0], before[1]), (x, y), w.position, w.radius).is_none() {
                break;
            }
            e.passed += 1;
        }
        e.latest = Some((msg.state, t));
        if !owns {
            return Filed::Kept;
        }
        if let Some(field) =
            [("world", e.world.is_none()), ("goal", e.goal.is_none())].iter().find(|f| f.1).map(|f| f.0)
        {
            let text = format!(
                "no {field} known for vehicle `{id}`: send world and goal with its first state (and again after an error naming them)"
            );
            return Filed::Refused(ApiError::invalid(field, text));
        }
        if !sets_context
            && let Some(assumed) = msg.context
            && e.version != Some(assumed)
        {
            let held = e.version.map_or("none".to_string(), |c| c.to_string());
            let text = format!(
                "the state assumes context {assumed} but this instance holds {held} for vehicle `{id}`: resend world and goal with context {assumed}"
            );
            return Filed::Refused(ApiError::invalid("context", text));
        }
        let job = Job { state: msg.state, seq: msg.seq, stamp: msg.stamp, t };
        if e.busy {
            return Filed::Waiting { replaced: e.pending.replace(job).is_some() };
        }
        e.busy = true;
        Filed::Plan(job)
    }

    /// The context to plan a busy vehicle's job against.
    pub fn context(&self, id: &str) -> Context {
        let e = self.map.get(id).expect("busy entries are never removed");
        Context {
            origin: e.origin,
            route: e.route[e.passed.min(e.route.len())..].to_vec(),
            passed: e.passed,
            world: e.world.clone().expect("checked before the job was filed"),
            goal: e.goal.expect("checked before the job was filed"),
            vehicle: e.vehicle.clone(),
            planner: e.planner.clone(),
            version: e.version,
        }
    }

    /// The newest state of every vehicle that could come within `reach` m of `(x, y)` before it is
    /// at rest (`intents::Heard`), in the frame at `frame`, for the plans of the others.
    pub fn heard(&self, frame: Option<crate::geo::Origin>, x: f64, y: f64, reach: f64) -> Vec<Heard> {
        self.map
            .iter()
            .filter_map(|(id, e)| {
                let (state, t) = e.latest?;
                let state = intents::reframed(state, crate::geo::Reframe::between(e.origin, frame));
                let stops_within =
                    braking_distance_bound(&e.vehicle, &state.velocity, e.planner.dt) + e.vehicle.reach();
                let far = (state.position[0] - x).hypot(state.position[1] - y) > reach + stops_within;
                (!far).then(|| Heard {
                    id: id.clone(),
                    state,
                    t,
                    vehicle: e.vehicle.clone(),
                    planner: e.planner.clone(),
                })
            })
            .collect()
    }

    /// A plan finished: the waiting job to plan next, or `None` (the vehicle is idle again).
    pub fn finish(&mut self, id: &str) -> Option<Job> {
        let e = self.map.get_mut(id).expect("busy entries are never removed");
        let next = e.pending.take();
        e.busy = next.is_some();
        next
    }

    /// Another instance answered `seq` for this vehicle.
    pub fn heard_answer(&mut self, id: &str, seq: u64) {
        if let Some(e) = self.map.get_mut(id) {
            e.newest_answered = e.newest_answered.max(Some(seq));
        }
    }

    /// Whether `seq` may still be answered (nobody answered it or a newer one); marks it answered.
    pub fn first_answer(&mut self, id: &str, seq: Option<u64>) -> bool {
        let (Some(seq), Some(e)) = (seq, self.map.get_mut(id)) else { return true };
        if e.newest_answered.is_some_and(|n| n >= seq) {
            return false;
        }
        e.newest_answered = Some(seq);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOW: f64 = 1.8e9;

    fn bounds() -> Bounds {
        Bounds {
            max_vehicles: 2,
            ttl: Duration::from_secs(60),
            max_age: Duration::from_secs(1),
            context_bytes: 1 << 20,
        }
    }

    fn state(seq: u64) -> StateMessage {
        StateMessage {
            state: StateSpec { position: [0.0, 0.0], heading: 0.0, velocity: crate::vehicle::Velocity::ZERO },
            seq: Some(seq),
            stamp: None,
            context: None,
            origin: None,
            goal: None,
            route: None,
            world: None,
            sensed: None,
            grid_update: None,
            vehicle: None,
            planner: None,
        }
    }

    fn first(seq: u64) -> StateMessage {
        StateMessage {
            goal: Some(Goal { position: [100.0, 0.0], radius: 5.0, then: None }),
            world: Some(WorldSpec::default()),
            ..state(seq)
        }
    }

    fn field(f: &Filed) -> Option<&str> {
        match f {
            Filed::Refused(e) => e.field.as_deref().or(Some(e.code.name())),
            _ => None,
        }
    }

    #[test]
    fn one_plan_in_flight_and_one_waiting() {
        let (mut s, t) = (Store::new(bounds()), Instant::now());
        assert!(matches!(s.file("a", first(0), true, t, NOW), Filed::Plan(_)));
        assert_eq!(s.file("a", state(1), true, t, NOW), Filed::Waiting { replaced: false });
        assert_eq!(s.file("a", state(2), true, t, NOW), Filed::Waiting { replaced: true });
        assert_eq!(s.finish("a").map(|j| j.seq), Some(Some(2)));
        assert_eq!(s.finish("a"), None);
        assert!(matches!(s.file("a", state(3), true, t, NOW), Filed::Plan(_)));
    }

    #[test]
    fn the_rules_in_order() {
        let (mut s, t) = (Store::new(bounds()), Instant::now());
        assert_eq!(field(&s.file("a", state(0), true, t, NOW)), Some("world"));
        assert_eq!(s.file("b", first(0), false, t, NOW), Filed::Kept);
        assert_eq!(field(&s.file("c", first(0), true, t, NOW)), Some("overloaded"));
        assert!(matches!(s.file("b", state(5), true, t, NOW), Filed::Plan(_)));
        s.finish("b");
        assert_eq!(field(&s.file("b", state(5), true, t, NOW)), Some("seq"));
        assert_eq!(
            field(&s.file("b", StateMessage { stamp: Some(NOW - 2.0), ..state(6) }, true, t, NOW)),
            Some("stamp")
        );
        assert!(matches!(
            s.file("b", StateMessage { stamp: Some(NOW - 0.5), ..state(6) }, true, t, NOW),
            Filed::Plan(_)
        ));
        s.finish("b");
        // A restart starts the count over.
        assert!(matches!(s.file("b", first(0), true, t, NOW), Filed::Plan(_)));
    }

    #[test]
    fn versions_budget_and_expiry() {
        let (mut s, t) = (Store::new(Bounds { context_bytes: 2000, ..bounds() }), Instant::now());
        assert!(matches!(s.file("a", StateMessage { context: Some(1), ..first(0) }, true, t, NOW), Filed::Plan(_)));
        assert_eq!(s.context("a").version, Some(1));
        s.finish("a");
        assert_eq!(field(&s.file("a", StateMessage { context: Some(2), ..state(1) }, true, t, NOW)), Some("context"));
        let big = WorldSpec {
            obstacles: vec![crate::world::ObstacleShape::Circle { center: [0.0, 0.0], radius: 1.0 }.into(); 100],
            bounds: None,
        };
        assert_eq!(field(&s.file("a", StateMessage { world: Some(big), ..state(2) }, true, t, NOW)), Some("world"));
        assert!(s.bytes() < 2000);
        s.expire(t + Duration::from_secs(61));
        assert_eq!((s.vehicles(), s.bytes()), (0, 0));
    }

    #[test]
    fn never_an_answer_older_than_one_heard() {
        let (mut s, t) = (Store::new(bounds()), Instant::now());
        s.file("a", first(0), true, t, NOW);
        s.heard_answer("a", 7);
        assert!(!s.first_answer("a", Some(7)));
        assert!(s.first_answer("a", Some(8)));
        assert!(!s.first_answer("a", Some(8)));
    }
}
