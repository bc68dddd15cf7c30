//! The other vehicles a streamed vehicle is planned among, with no transport in it.
//!
//! Every instance hears every vehicle's states and intents on the stream. An *intent* is where a
//! vehicle will be if it flies its newest command for one control period and then brakes
//! (`Plan::intent`, the path its braking check proved clear), time-stamped on the wall clock.
//! When an instance plans one of its vehicles it takes every other vehicle nearby as a moving
//! obstacle: by its newest intent, or, for one that has announced none yet, braking straight from
//! its newest state. This is the fleet simulation's rule (`fleet.rs`) carried over to vehicles
//! planned by different instances, in parallel and over a network (api/zenoh.md, "Fleets over the
//! stream", says what that costs the guarantee).
//!
//! Each vehicle's states and intents are in the local frame of its own context's origin (a
//! station may report each vehicle about its own home). A plan takes the others in its vehicle's
//! frame: an intent or a state about another origin is moved into it through latitude and
//! longitude ([`Reframe`]); one without an origin, or planned without one, is taken as given.

use std::borrow::Cow;
use std::collections::HashMap;
use std::time::{Duration, Instant};

use crate::api::validate::{point, positive};
use crate::api::{ApiError, StateSpec};
use crate::geo::{Origin, Reframe};
use crate::planner::PlannerParams;
use crate::rollout::braking_positions;
use crate::vehicle::{Response, State, Vehicle, Velocity, braking_distance_bound, braking_time_bound};
use crate::window::fallbacks;
use crate::world::Announced;

/// Most points an intent may carry (a braking path from 1000 m/s at dt = 0.2 s has fewer).
pub const MAX_PATH: usize = 4096;

/// An intent as it came off the wire, checked, fields named as in the message: the footprint (a
/// circle of `radius`, m) at `path[k]` at wall-clock time `stamp + k dt` (Unix seconds). Kept as an
/// announced path on the Unix clock (`t_start` is the stamp), put on a plan's clock by
/// [`Announced::on_clock`].
pub fn checked(stamp: f64, dt: f64, radius: f64, path: &[[f64; 2]]) -> Result<Announced, ApiError> {
    if !stamp.is_finite() {
        return Err(ApiError::invalid("stamp", "must be a finite number of Unix seconds"));
    }
    positive("dt", dt)?;
    positive("radius", radius)?;
    if path.is_empty() || path.len() > MAX_PATH {
        return Err(ApiError::invalid("path", format!("must hold 1 to {MAX_PATH} points, got {}", path.len())));
    }
    for (i, p) in path.iter().enumerate() {
        point(&format!("path.{i}"), p)?;
    }
    Ok(Announced::new(stamp, dt, path.iter().map(|p| (p[0], p[1])).collect(), radius))
}

/// A vehicle's newest state as heard, for one that has announced no intent.
#[derive(Clone, Debug)]
pub struct Heard {
    pub id: String,
    pub state: StateSpec,
    /// Unix seconds: the state's stamp, or when it was heard.
    pub t: f64,
    pub vehicle: Vehicle,
    pub planner: PlannerParams,
}

/// A state in another frame (`reframe`: from the state's frame to the plan's). The velocity is in
/// the body frame, so only the position and the heading move.
pub fn reframed(mut state: StateSpec, reframe: Option<Reframe>) -> StateSpec {
    if let Some(r) = reframe {
        (state.position, state.heading) = r.pose(state.position, state.heading);
    }
    state
}

impl Heard {
    /// Braking straight from the state, as its own planner would step it (on the Unix clock).
    pub fn intent(&self) -> Announced {
        self.braking(&Velocity::ZERO)
    }

    /// Every way its planner may have it brake from the state (each fallback of its mode): where
    /// it goes if its last command ran out at this state and the path it announced with that
    /// command has not been heard.
    pub fn fallbacks(&self) -> Vec<Announced> {
        fallbacks(self.planner.mode, &self.vehicle).iter().map(|f| self.braking(f)).collect()
    }

    fn braking(&self, fallback: &Velocity) -> Announced {
        let response = Response::new(&self.vehicle, self.planner.dt, self.planner.envelope);
        let path = braking_positions(&response, &response.pose(&State::from(&self.state)), fallback);
        Announced::new(self.t, self.planner.dt, path, self.vehicle.reach())
    }

    /// Whether `intent` is older than the one made a period before this state, the one whose
    /// command ran up to it.
    fn outruns(&self, intent: &Announced) -> bool {
        intent.t_start < self.t - 1.5 * self.planner.dt
    }
}

/// A plan about to be made: vehicle `me` (a `vehicle` at `(x, y)`, m, in the frame at `frame`,
/// moving at `speed`, m/s) from its state at `t` (Unix seconds), planning every `dt` s.
#[derive(Clone, Copy, Debug)]
pub struct Cycle<'a> {
    pub me: &'a str,
    pub vehicle: &'a Vehicle,
    pub frame: Option<Origin>,
    pub x: f64,
    pub y: f64,
    pub t: f64,
    pub dt: f64,
    pub speed: f64,
}

/// An intent as held: its path, the origin of the frame it is in, and when it was heard.
struct Held {
    intent: Announced,
    frame: Option<Origin>,
    heard: Instant,
}

/// The newest intent of every vehicle heard (on the Unix clock), forgotten after `ttl` without a
/// new one.
pub struct Board {
    intents: HashMap<String, Held>,
    max: usize,
    ttl: Duration,
}

impl Board {
    pub fn new(max: usize, ttl: Duration) -> Self {
        Board { intents: HashMap::new(), max: max.max(1), ttl }
    }

    pub fn len(&self) -> usize {
        self.intents.len()
    }

    pub fn is_empty(&self) -> bool {
        self.intents.is_empty()
    }

    /// File `intent` for vehicle `id` (in the frame at `frame`) if it is newer than the one held.
    /// `false`: not taken (older, or the board is full of live vehicles).
    pub fn file(&mut self, id: &str, intent: Announced, frame: Option<Origin>, now: Instant) -> bool {
        if let Some(held) = self.intents.get_mut(id) {
            if intent.t_start <= held.intent.t_start {
                return false;
            }
            *held = Held { intent, frame, heard: now };
            return true;
        }
        if self.intents.len() >= self.max {
            self.expire(now);
        }
        if self.intents.len() >= self.max {
            return false;
        }
        self.intents.insert(id.to_string(), Held { intent, frame, heard: now });
        true
    }

    /// The intent held for `id`, in its own frame.
    pub fn get(&self, id: &str) -> Option<&Announced> {
        self.intents.get(id).map(|h| &h.intent)
    }

    pub fn expire(&mut self, now: Instant) {
        let ttl = self.ttl;
        self.intents.retain(|_, h| now.duration_since(h.heard) < ttl);
    }

    /// Every intent held but `me`'s, in the frame at `frame`.
    fn seen<'a>(&'a self, me: &'a str, frame: Option<Origin>) -> impl Iterator<Item = (&'a str, Cow<'a, Announced>)> {
        self.intents.iter().filter(move |(id, _)| id.as_str() != me).map(move |(id, h)| {
            let intent = match Reframe::between(h.frame, frame) {
                Some(r) => {
                    let points = h.intent.points.iter().map(|&(x, y)| r.point([x, y]).into()).collect();
                    Cow::Owned(Announced::new(h.intent.t_start, h.intent.dt, points, h.intent.radius))
                }
                None => Cow::Borrowed(&h.intent),
            };
            (id.as_str(), intent)
        })
    }

    /// The vehicles that `me` gives way to in this cycle (`cycle`), as the fleet simulation plans
    /// its vehicles one after the other: of each pair, the later plan is checked against the
    /// earlier one's fresh path, never two fresh paths each against the other's old one. So `me`
    /// waits (bounded) until it holds, of every vehicle close enough that the two next paths could
    /// touch (each within its [`next_reach`]; the other's limits taken to be `me`'s, which an
    /// intent does not carry):
    /// - for one before it in the fleet's order (a smaller id), the intent of this cycle;
    /// - for one after it, the intent of the cycle before (the path it flies if its own new plan,
    ///   made after this one and checked against it, does not come), or else its state of this
    ///   cycle: [`Board::others`] then takes every way it may brake from there.
    ///
    /// A vehicle is taken to plan this cycle if its newest intent is about one period old, or if
    /// its state of this cycle has been heard (`heard`: the intent may come later than the state
    /// that follows it, by another link or another instance). One out of phase by more than half a
    /// period has announced already; one whose newest intent is over two and a half periods older
    /// than the one wanted has stopped answering and is waited for no longer. Nothing waits on a
    /// plan that waits on it: a vehicle after `me` whose owner skipped a state (a newer one came
    /// while it was busy) has no intent of the cycle before, and its next plan gives way to `me`,
    /// so `me` stops waiting once that vehicle's state of this cycle is heard.
    pub fn due(&self, cycle: &Cycle, heard: &[Heard]) -> Vec<String> {
        let Cycle { me, vehicle, frame, x, y, t, dt, speed } = *cycle;
        let mine = next_reach(vehicle, speed, dt);
        let close = |i: &Announced| {
            let (px, py) = i.at(t);
            let theirs = next_reach(vehicle, i.speed_at(t), i.dt) - vehicle.reach() + i.radius;
            (px - x).hypot(py - y) <= mine + theirs
        };
        let wanted = |id: &str, have: f64| {
            let before = id < me;
            let in_step = (before && have >= t - 1.5 * dt && have < t - 0.5 * dt).then_some(t);
            // A state from a later cycle than this one asks for no more than this cycle's intent.
            let by_state = heard
                .iter()
                .find(|h| h.id == id)
                .filter(|h| before || h.t < t - 0.5 * dt)
                .map(|h| h.t.min(if before { t } else { t - dt }));
            in_step.into_iter().chain(by_state).reduce(f64::max)
        };
        self.seen(me, frame)
            .filter(|(id, i)| {
                let have = i.t_start;
                wanted(id, have).is_some_and(|want| have < want - 0.5 * dt && have >= want - 2.5 * dt) && close(i)
            })
            .map(|(id, _)| id.to_string())
            .collect()
    }

    /// The paths of every vehicle but `me` that come within `reach` m of `(x, y)`: its intent;
    /// braking from its state (`heard`) if it has announced none; every way it may brake from its
    /// state if its newest intent is older than the one whose command ran up to that state (late,
    /// or never made). `(x, y)`, `heard` and the paths returned are in the frame at `frame`.
    pub fn others(
        &self,
        me: &str,
        frame: Option<Origin>,
        heard: &[Heard],
        x: f64,
        y: f64,
        reach: f64,
    ) -> Vec<Announced> {
        let announced = self.seen(me, frame).flat_map(|(id, i)| match heard.iter().find(|h| h.id == id) {
            Some(h) if h.outruns(&i) => h.fallbacks(),
            _ => vec![i.into_owned()],
        });
        let unannounced = heard.iter().filter(|h| h.id != me && !self.intents.contains_key(&h.id)).map(Heard::intent);
        announced.chain(unannounced).filter(|i| near(i, x, y, reach)).collect()
    }
}

/// How far (m) from where it is a vehicle's next plan can take it before it is at rest: one
/// period at up to the speed it can reach in that period, then the longest braking from there,
/// plus its radius.
pub fn next_reach(vehicle: &Vehicle, speed: f64, dt: f64) -> f64 {
    let v = speed + vehicle.ax_max.max(vehicle.ay_max) * dt;
    let fastest = Velocity::new(v.min(vehicle.vx_max.max(-vehicle.vx_min)), v.min(vehicle.vy_max), 0.0);
    v * dt + braking_distance_bound(vehicle, &fastest, dt) + vehicle.reach()
}

/// How far (m) a vehicle can get within its planner's look-ahead: its top speed for the horizon
/// and the longest braking after it, plus its own radius. Others farther off are left out of its
/// plans: they are few near any one vehicle, but each one kept costs every rollout a check.
pub fn reach(vehicle: &Vehicle, planner: &PlannerParams) -> f64 {
    let speed = vehicle.vx_max.max(-vehicle.vx_min).hypot(vehicle.vy_max);
    speed * (planner.horizon + braking_time_bound(vehicle, planner.dt)) + vehicle.reach()
}

/// Whether the footprint anywhere along `i`'s path comes within `reach` m of `(x, y)`.
fn near(i: &Announced, x: f64, y: f64, reach: f64) -> bool {
    i.rest_clearance(x, y, f64::NEG_INFINITY) <= reach
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intent(stamp: f64, path: &[[f64; 2]]) -> Announced {
        checked(stamp, 0.2, 1.0, path).unwrap()
    }

    #[test]
    fn the_newest_intent_wins_and_quiet_ones_are_forgotten() {
        let (mut b, t) = (Board::new(2, Duration::from_secs(60)), Instant::now());
        assert!(b.file("a", intent(10.0, &[[0.0, 0.0]]), None, t));
        assert!(!b.file("a", intent(9.0, &[[5.0, 0.0]]), None, t), "an older intent, reordered on the way, is ignored");
        assert!(b.file("a", intent(11.0, &[[1.0, 0.0]]), None, t));
        assert_eq!(b.get("a").unwrap().points, [(1.0, 0.0)]);
        assert!(b.file("b", intent(10.0, &[[0.0, 0.0]]), None, t));
        assert!(!b.file("c", intent(10.0, &[[0.0, 0.0]]), None, t), "full of live vehicles");
        assert!(
            b.file("c", intent(10.0, &[[0.0, 0.0]]), None, t + Duration::from_secs(61)),
            "after the others went quiet"
        );
        assert_eq!(b.len(), 1);
    }

    #[test]
    fn others_are_intents_else_braking_from_the_newest_state() {
        let mut b = Board::new(8, Duration::from_secs(60));
        // `a`'s intent of the period before its newest state
        b.file("a", intent(11.8, &[[0.0, 0.0]]), None, Instant::now());
        let moving = StateSpec { position: [50.0, 0.0], heading: 0.0, velocity: Velocity::new(10.0, 0.0, 0.0) };
        let heard = |id: &str| Heard {
            id: id.into(),
            state: moving,
            t: 12.0,
            vehicle: Vehicle::default(),
            planner: PlannerParams::default(),
        };
        let others = b.others("me", None, &[heard("a"), heard("b"), heard("me")], 0.0, 0.0, 100.0);
        assert_eq!(others.len(), 2, "a by its intent, b by its state, not me: {others:?}");
        assert_eq!(b.others("me", None, &[heard("b")], 0.0, 1000.0, 100.0).len(), 0, "none near");
        let braking = others.iter().find(|i| i.t_start == 12.0).unwrap();
        assert_eq!(braking.points[0], (50.0, 0.0));
        let last = braking.points.last().unwrap();
        assert!(last.0 > 50.0 && last.1 == 0.0, "brakes straight ahead, north: {last:?}");
    }

    #[test]
    fn a_path_is_put_on_the_plan_clock_and_far_ones_are_left_out() {
        let mut b = Board::new(8, Duration::from_secs(60));
        b.file("near", intent(100.0, &[[0.0, 0.0], [0.0, 2.0]]), None, Instant::now());
        b.file("far", intent(100.0, &[[500.0, 0.0], [510.0, 0.0]]), None, Instant::now());
        let kept = b.others("me", None, &[], 0.0, 50.0, 60.0);
        assert_eq!(kept.len(), 1);
        let on_plan_clock = kept[0].on_clock(101.0);
        assert_eq!(on_plan_clock.t_start, -1.0);
        // One second after its stamp it has reached its last point and rests there.
        assert_eq!(on_plan_clock.at(0.0), (0.0, 2.0));
    }

    #[test]
    fn a_vehicle_waits_for_those_before_it_planning_the_same_cycle() {
        let (mut b, now, v) = (Board::new(8, Duration::from_secs(60)), Instant::now(), Vehicle::default());
        let at = |stamp: f64, x: f64| intent(stamp, &[[x, 0.0]]);
        b.file("a", at(9.8, 4.0), None, now); // a cycle old: due
        b.file("b", at(9.93, 4.0), None, now); // more than half a period out of phase: announced already
        b.file("c", at(9.0, 4.0), None, now); // quiet for five cycles
        b.file("d", at(9.8, 100.0), None, now); // both at hover, 100 m apart: no next plan reaches
        // (and the others 4 m off, footprints 1.5 m: within a step's reach at hover)
        b.file("z", at(9.8, 4.0), None, now); // after `m` in the order: it waits for `m`, not `m` for it
        let cycle = |speed: f64| Cycle { me: "m", vehicle: &v, frame: None, x: 0.0, y: 0.0, t: 10.0, dt: 0.2, speed };
        assert_eq!(b.due(&cycle(0.0), &[]), ["a"]);
        // At 30 m/s, `d` is within reach of `m`'s next plan.
        assert_eq!(b.due(&cycle(30.0), &[]).len(), 2);
        b.file("a", at(10.0, 4.0), None, now);
        b.file("d", at(10.0, 100.0), None, now);
        assert!(b.due(&cycle(30.0), &[]).is_empty());
    }

    /// The intent a vehicle sent before its command can reach another instance after the state
    /// the ground station sent on that command (another link, or read in another order): the
    /// vehicle's state of this cycle says it is planning, and the plans wait for what is missing.
    #[test]
    fn a_late_intent_is_waited_for_when_the_state_after_it_was_heard() {
        let (mut b, now, v) = (Board::new(8, Duration::from_secs(60)), Instant::now(), Vehicle::default());
        let at = |stamp: f64| intent(stamp, &[[4.0, 0.0]]);
        let state = |id: &str, t: f64| Heard {
            id: id.into(),
            state: StateSpec { position: [4.0, 0.0], heading: 0.0, velocity: Velocity::ZERO },
            t,
            vehicle: v.clone(),
            planner: PlannerParams::default(),
        };
        let cycle = Cycle { me: "m", vehicle: &v, frame: None, x: 0.0, y: 0.0, t: 10.0, dt: 0.2, speed: 0.0 };
        // Both others' newest intents are two cycles old: the one of 9.8 is on its way.
        b.file("a", at(9.6), None, now);
        b.file("z", at(9.6), None, now);
        let heard = [state("a", 10.0), state("z", 10.0)];
        let mut due = b.due(&cycle, &heard);
        due.sort();
        assert_eq!(due, ["a"], "`a` for this cycle's intent; `z`'s state of this cycle stands in for its last intent");
        // Both intents are older than the ones whose commands ran up to the states heard: each
        // vehicle is taken by its three ways to brake from its state.
        let others = b.others("m", None, &heard, 0.0, 0.0, 100.0);
        assert_eq!(others.len(), 6, "{others:?}");
        assert!(others.iter().all(|i| i.t_start == 10.0));
        // Before `z`'s state of this cycle is heard, `m` waits for `z`'s intent of the last cycle.
        let earlier = [state("a", 10.0), state("z", 9.8)];
        let mut due = b.due(&cycle, &earlier);
        due.sort();
        assert_eq!(due, ["a", "z"]);
        assert!(b.due(&cycle, &[]).is_empty(), "without the states, neither looks like planning now");
        b.file("z", at(9.8), None, now);
        assert_eq!(b.due(&cycle, &heard), ["a"], "the one `m` gives way to after, not before");
        assert_eq!(b.others("m", None, &heard, 0.0, 0.0, 100.0).len(), 3 + 1, "`z` by its intent now");
        b.file("a", at(9.8), None, now);
        assert_eq!(b.due(&cycle, &heard), ["a"], "its intent of this cycle is still to come");
        b.file("a", at(10.0), None, now);
        assert!(b.due(&cycle, &heard).is_empty());
        assert_eq!(b.others("m", None, &heard, 0.0, 0.0, 100.0).len(), 2, "each by its intent");
        // A vehicle whose owner stopped answering (its newest intent 3 cycles older than the one
        // wanted) holds nobody up.
        b.file("q", at(9.2), None, now);
        assert!(b.due(&cycle, &[state("q", 10.0)]).is_empty());
    }

    #[test]
    fn bad_intents_are_refused_naming_the_field() {
        let field = |stamp: f64, dt: f64, path: &[[f64; 2]]| checked(stamp, dt, 1.0, path).unwrap_err().field.unwrap();
        assert_eq!(field(f64::NAN, 0.2, &[[0.0, 0.0]]), "stamp");
        assert_eq!(field(1.0, 0.2, &[]), "path");
        assert_eq!(field(1.0, 0.2, &[[0.0, 0.0], [f64::INFINITY, 0.0]]), "path.1.0");
        assert_eq!(field(1.0, 0.0, &[[0.0, 0.0]]), "dt");
        assert!(checked(1.0, 0.2, 1.0, &[[0.0, 0.0]]).is_ok());
    }

    #[test]
    fn an_intent_about_another_origin_is_taken_where_it_is() {
        let a = Origin { lat: 47.3977, lon: 8.5456, alt: 0.0 };
        let b = Origin { lat: 47.4067, lon: 8.5456, alt: 0.0 };
        let mut board = Board::new(8, Duration::from_secs(60));
        board.file("x", intent(100.0, &[[0.0, 0.0], [0.0, 2.0]]), Some(a), Instant::now());
        assert_eq!(board.others("me", Some(a), &[], 0.0, 0.0, 50.0).len(), 1, "in its own frame");
        assert_eq!(board.others("me", None, &[], 0.0, 0.0, 50.0).len(), 1, "a plan without a frame takes it as given");
        // In the frame of `b`, 1 km north, `x` is 1 km south of the origin, not at it.
        assert!(board.others("me", Some(b), &[], 0.0, 0.0, 50.0).is_empty());
        let r = Reframe::between(Some(a), Some(b)).unwrap();
        let q = r.point([0.0, 0.0]);
        assert!((q[0] + 1000.0).abs() < 5.0 && q[1].abs() < 1.0, "{q:?}");
        let there = board.others("me", Some(b), &[], q[0], q[1], 50.0);
        assert_eq!(there.len(), 1);
        let p = there[0].points[1];
        let want = r.point([0.0, 2.0]);
        assert!((p.0 - want[0]).abs() < 1e-9 && (p.1 - want[1]).abs() < 1e-9, "{p:?} against {want:?}");
        // A state heard about `a` moves with it, heading and all.
        let state = StateSpec { position: [0.0, 0.0], heading: 0.0, velocity: Velocity::new(5.0, 0.0, 0.0) };
        let moved = reframed(state, Some(r));
        assert_eq!(moved.position, q);
        assert!(moved.heading.abs() < 1e-3 && moved.velocity == state.velocity);
    }
}
