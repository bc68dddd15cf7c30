//! The closed loop: plan every control period, hold the command for that period through
//! the response model, referee the flown segment with the exact distance, and stop with an outcome.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::planner::{PlanStatus, Planner};
use crate::rollout::{Goal, leg};
use crate::vehicle::{Command, Pose, State};
use crate::world::{ClearanceField, Outline, Traffic, World, pose_segment_clearance, segment_clearance};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Within the goal radius.
    Reached,
    /// The footprint touched an obstacle or left the bounds while flying into it (a planner bug: tests
    /// show it never happens with obstacles that move as predicted).
    Collided,
    /// A moving obstacle touched the footprint while the vehicle was at rest or moving away from it:
    /// something came at the vehicle that it had no way to escape (passive safety promises no more).
    Struck,
    /// No progress toward the target over the stall window: a local minimum.
    Stalled,
    /// The time budget ran out.
    Timeout,
    /// The caller gave up (client gone, deadline passed).
    Cancelled,
}

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Reached => "reached",
            Outcome::Collided => "collided",
            Outcome::Struck => "struck",
            Outcome::Stalled => "stalled",
            Outcome::Timeout => "timeout",
            Outcome::Cancelled => "cancelled",
        }
    }
}

/// When a flight ends without reaching the target.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Simulated-time budget, s.
    pub max_time: f64,
    /// Stalled if the best distance to the target has not improved by `stall_progress` metres
    /// within the last `stall_window` seconds.
    pub stall_window: f64,
    pub stall_progress: f64,
}

impl Budget {
    /// `max_time` seconds with the paper vehicle's stall rule (1 m in 24 s).
    pub fn new(max_time: f64) -> Self {
        Budget::for_vehicle(max_time, &crate::vehicle::Vehicle::default())
    }
    /// `max_time` seconds with the stall rule scaled to `vehicle` (`scaling::stall_progress`).
    pub fn for_vehicle(max_time: f64, vehicle: &crate::vehicle::Vehicle) -> Self {
        Budget {
            max_time,
            stall_window: crate::scaling::stall_window(vehicle),
            stall_progress: crate::scaling::stall_progress(vehicle),
        }
    }
}

/// One recorded step.
#[derive(Clone, Debug)]
pub struct Step {
    pub t: f64,
    pub state: State,
    /// The command held from this step to the next (the last step repeats the previous one).
    pub command: Command,
    pub terms: [f64; crate::objective::MAX_TERMS],
    pub total: f64,
    pub evaluated: usize,
    pub admissible: usize,
    pub status: PlanStatus,
    /// Exact footprint clearance here, m.
    pub clearance: f64,
    pub plan_time_us: u64,
}

#[derive(Clone, Debug)]
pub struct Flight {
    pub outcome: Outcome,
    /// Time to target when reached, else time simulated, s.
    pub time: f64,
    pub path_length: f64,
    /// Smallest exact footprint clearance along the flown path, m.
    pub min_clearance: f64,
    pub steps: Vec<Step>,
    /// When each waypoint of the route was passed, s, in order (the last is `time` if reached).
    pub passed: Vec<f64>,
}

impl Flight {
    pub fn top_speed(&self) -> f64 {
        self.steps.iter().map(|s| s.state.velocity.speed()).fold(0.0, f64::max)
    }
    pub fn mean_speed(&self) -> f64 {
        if self.time > 0.0 { self.path_length / self.time } else { 0.0 }
    }
    pub fn max_lateral_speed(&self) -> f64 {
        self.steps.iter().map(|s| s.state.velocity.vy.abs()).fold(0.0, f64::max)
    }
    /// Median and 99th percentile of planning time per cycle, microseconds.
    pub fn plan_time_us(&self) -> (u64, u64) {
        let mut t: Vec<u64> = self.steps.iter().filter(|s| s.evaluated > 0).map(|s| s.plan_time_us).collect();
        if t.is_empty() {
            return (0, 0);
        }
        t.sort_unstable();
        let pick = |q: f64| t[((t.len() - 1) as f64 * q).round() as usize];
        (pick(0.5), pick(0.99))
    }
}

/// A monotonic clock in microseconds, read around each planning cycle to report its cost. The
/// simulation itself never depends on it: pass [`no_clock`] for replies that are the same bytes on
/// every run.
pub type Clock = fn() -> u64;

/// The process's monotonic clock, in microseconds since its first reading.
pub fn wall_clock() -> u64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_micros() as u64
}

/// A clock that stands still: every cycle is reported as taking 0 us.
pub fn no_clock() -> u64 {
    0
}

/// Fly from `start` through each of `route`'s waypoints in order (a lone goal is a route of one)
/// within `budget`. `cancel`, when set, ends the flight at the next cycle
/// with [`Outcome::Cancelled`]; `clock` times the planning cycles. `traffic` moves on the flight's
/// clock (t = 0 at the start): the planner sees it where it is at each cycle and the referee checks
/// each flown segment against each moving obstacle where it is along that segment, exactly.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    planner: &mut Planner,
    world: &World,
    field: &ClearanceField,
    traffic: &Traffic,
    start: &State,
    route: &[Goal],
    budget: Budget,
    cancel: Option<&AtomicBool>,
    clock: Clock,
) -> Flight {
    let mut sortie = Sortie::new(planner, world, traffic, start, route, budget);
    while let Some(next) = sortie.plan(planner, field, traffic, cancel, clock) {
        sortie.fly(world, traffic, next);
    }
    sortie.finish()
}

/// A flight in progress, one control period at a time: [`simulate`] flies one, `fleet` flies several
/// side by side. Each period is [`Sortie::plan`] (end conditions, then a plan from the current state)
/// followed by [`Sortie::fly`] (the planned segment, refereed).
pub struct Sortie {
    pub pose: Pose,
    /// Exact centre distance at `pose` to the nearest obstacle, still or moving.
    here: f64,
    radius: f64,
    /// The vehicle's outline, if it has one: contact is judged against it, not the disc of `radius`.
    outline: Option<Outline>,
    dt: f64,
    max_steps: usize,
    budget: Budget,
    steps: Vec<Step>,
    path_length: f64,
    min_clearance: f64,
    /// (time, distance) whenever the best distance to the target improved.
    best: (f64, f64),
    /// Set when the flight has ended.
    pub outcome: Option<Outcome>,
    /// The last plan's announced path (`Plan::intent`; empty without traffic).
    pub intent: Vec<(f64, f64)>,
    route: Vec<Goal>,
    /// The waypoint flown to, and when each before it was passed.
    leg: usize,
    passed: Vec<f64>,
    /// A waypoint was passed in flight: the planner is aimed at the next one before it plans.
    aim: bool,
}

impl Sortie {
    pub fn new(
        planner: &Planner,
        world: &World,
        traffic: &Traffic,
        start: &State,
        route: &[Goal],
        budget: Budget,
    ) -> Self {
        assert!(!route.is_empty(), "a flight has somewhere to go");
        let (dt, radius) = (planner.params.dt, planner.vehicle().reach());
        let outline = planner.vehicle().footprint.clone();
        let max_steps = (budget.max_time / dt).round() as usize;
        let here = footprint_distance(world, outline.as_ref(), radius, start.x, start.y, start.heading)
            .min(traffic.distance(start.x, start.y, 0.0));
        Sortie {
            pose: planner.response.pose(start),
            here,
            radius,
            outline,
            dt,
            max_steps,
            budget,
            steps: Vec::with_capacity(max_steps + 1),
            path_length: 0.0,
            min_clearance: here - radius,
            best: (0.0, f64::INFINITY),
            outcome: None,
            intent: Vec::new(),
            route: route.to_vec(),
            leg: 0,
            passed: Vec::new(),
            aim: false,
        }
    }

    /// The planner's target now: the waypoint flown to, knowing the route past it.
    pub fn goal(&self) -> Goal {
        leg(&self.route, self.leg)
    }

    /// Marks the waypoint flown to as passed at `t` and turns to the next one; the distance
    /// toward which the stall rule measures progress starts over.
    fn pass(&mut self, t: f64) {
        self.passed.push(t);
        self.leg += 1;
        self.aim = true;
        let (s, g) = (self.pose.state, self.goal());
        self.best = (t, g.distance(s.x, s.y));
    }

    /// Time (s) of the current state.
    pub fn t(&self) -> f64 {
        self.steps.len() as f64 * self.dt
    }

    /// The next period: end the flight if it is over (returns `None`), else plan from the current
    /// state against `traffic` and return the pose the command leads to, not yet flown.
    pub fn plan(
        &mut self,
        planner: &mut Planner,
        field: &ClearanceField,
        traffic: &Traffic,
        cancel: Option<&AtomicBool>,
        clock: Clock,
    ) -> Option<Pose> {
        if self.outcome.is_some() {
            return None;
        }
        let (k, t, s) = (self.steps.len(), self.t(), self.pose.state);
        if k == 0 {
            self.best = (0.0, self.goal().distance(s.x, s.y));
        }
        // A start (or a state) inside waypoints flown through has passed them.
        while self.leg + 1 < self.route.len() && self.goal().distance(s.x, s.y) <= self.goal().radius {
            self.pass(t);
        }
        let goal = &self.goal();
        if std::mem::take(&mut self.aim) {
            planner.aim(goal);
        }
        let d = goal.distance(s.x, s.y);
        let mut record = Step {
            t,
            state: s,
            command: self.steps.last().map_or(Command::ZERO, |p: &Step| p.command),
            terms: Default::default(),
            total: 0.0,
            evaluated: 0,
            admissible: 0,
            status: PlanStatus::Ok,
            clearance: self.here - self.radius,
            plan_time_us: 0,
        };
        let ended = if self.here - self.radius <= 0.0 {
            Some(Outcome::Collided)
        } else if d <= goal.radius {
            self.passed.push(t);
            Some(Outcome::Reached)
        } else if t - self.best.0 >= self.budget.stall_window {
            Some(Outcome::Stalled)
        } else if k >= self.max_steps {
            Some(Outcome::Timeout)
        } else if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            Some(Outcome::Cancelled)
        } else {
            None
        };
        if let Some(outcome) = ended {
            self.steps.push(record);
            self.outcome = Some(outcome);
            return None;
        }
        let began = clock();
        let plan = planner.plan_from(&self.pose, goal, field, traffic, t, false);
        record.plan_time_us = clock().saturating_sub(began);
        record.command = plan.command;
        record.terms = plan.score.terms;
        record.total = plan.score.total;
        record.evaluated = plan.evaluated;
        record.admissible = plan.admissible;
        record.status = plan.status;
        self.steps.push(record);
        self.intent = plan.intent;
        Some(planner.response.step(&self.pose, &plan.command))
    }

    /// Fly the period just planned, to `next`: referee the segment against the still `world` and
    /// the moving obstacles of `traffic` where they truly are along it.
    pub fn fly(&mut self, world: &World, traffic: &Traffic, next: Pose) {
        let (radius, dt) = (self.radius, self.dt);
        // The period's start (written as `plan` did, so that times are the same bits).
        let t = (self.steps.len() - 1) as f64 * dt;
        let outline = self.outline.as_ref();
        let exact = |x: f64, y: f64, heading: f64| footprint_distance(world, outline, radius, x, y, heading);
        let s = self.pose.state;
        let (a, b) = ((s.x, s.y), (next.state.x, next.state.y));
        let still = exact(b.0, b.1, next.state.heading);
        let there = still.min(traffic.distance(b.0, b.1, t + dt));
        // Refine only where this segment could lower the flight's minimum (or touch).
        let enough = (self.min_clearance + radius).max(radius);
        let (pa, pb) = ((s.x, s.y, s.heading), (b.0, b.1, next.state.heading));
        let from = exact(pa.0, pa.1, pa.2);
        // A contact is called only where the refined bound is below zero: refined to a centimetre,
        // or to half the room at the segment's ends where that is less (the planner refines its own
        // checks as finely, and an outline may pass within millimetres).
        let tol = REFEREE_TOL.min(0.5 * (from.min(still) - radius)).max(FINEST_REFEREE_TOL);
        let seg_still = match outline {
            Some(o) => pose_segment_clearance(&exact, pa, pb, from, still, o.reach(), enough, tol),
            None => {
                let centre = |x: f64, y: f64| world.distance(x, y);
                segment_clearance(&centre, a, b, from, still, enough, tol)
            }
        };
        let seg_moving = traffic.segment_clearance(a, t, b, t + dt, enough, 0.01);
        let seg = seg_still.min(seg_moving);
        self.min_clearance = self.min_clearance.min(seg - radius);
        self.path_length += (b.0 - a.0).hypot(b.1 - a.1);
        let goal = self.goal();
        let nd = goal.distance(b.0, b.1);
        if nd < self.best.1 - self.budget.stall_progress {
            self.best = (t + dt, nd);
        }
        self.pose = next;
        self.here = there;
        // A waypoint flown through is passed where the segment comes within its radius: at speed
        // the vehicle may cross the disc between two states.
        if self.leg + 1 < self.route.len()
            && let Some(f) = entry(a, b, goal.position, goal.radius)
        {
            self.pass(t + f * dt);
        }
        if seg - radius <= 0.0 {
            // The contact happened inside this segment.
            let outcome = if seg_still - radius <= 0.0 || driving_into(traffic, &s, a, b, t + dt) {
                Outcome::Collided
            } else {
                Outcome::Struck
            };
            self.end(outcome, t + dt, seg - radius);
        }
    }

    /// End the flight at the current pose, reached at time `t` (s), with `outcome` and the footprint
    /// `clearance` (m) from what ended it (a fleet ends flights on contacts between its vehicles).
    pub fn end(&mut self, outcome: Outcome, t: f64, clearance: f64) {
        self.min_clearance = self.min_clearance.min(clearance);
        let last = self.steps.last().expect("a flight ends after a planned period").clone();
        self.steps.push(Step { t, state: self.pose.state, clearance: self.here - self.radius, ..last });
        self.outcome = Some(outcome);
    }

    pub fn finish(self) -> Flight {
        let time = self.steps.last().map_or(0.0, |s| s.t);
        Flight {
            outcome: self.outcome.unwrap_or(Outcome::Timeout),
            time,
            path_length: self.path_length,
            min_clearance: self.min_clearance,
            steps: self.steps,
            passed: self.passed,
        }
    }
}

/// The fraction (0 to 1) of the way from `a` to `b` at which the segment first comes within
/// `radius` of `c`, if it does.
pub fn entry(a: (f64, f64), b: (f64, f64), c: [f64; 2], radius: f64) -> Option<f64> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (fx, fy) = (a.0 - c[0], a.1 - c[1]);
    let (qa, qb, qc) = (dx * dx + dy * dy, 2.0 * (fx * dx + fy * dy), fx * fx + fy * fy - radius * radius);
    if qc <= 0.0 {
        return Some(0.0);
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if qa == 0.0 || disc < 0.0 {
        return None;
    }
    let f = (-qb - disc.sqrt()) / (2.0 * qa);
    (0.0..=1.0).contains(&f).then_some(f)
}

/// The referee refines a segment's clearance to within this (m), or to half the room at its ends.
const REFEREE_TOL: f64 = 0.01;
const FINEST_REFEREE_TOL: f64 = 1e-5;

/// Exact distance (m) from the footprint at pose `(x, y, heading)` to the still obstacles, plus
/// `radius`: the centre's distance for a disc; for an outline, its clearance plus the radius of the
/// disc that holds it (so that both compare with the same `radius`).
fn footprint_distance(world: &World, outline: Option<&Outline>, radius: f64, x: f64, y: f64, heading: f64) -> f64 {
    match outline {
        None => world.distance(x, y),
        Some(o) => radius + world.outline_clearance(o, x, y, heading),
    }
}

/// Was the vehicle, flying from `a` to `b` (in state `s` at the segment's start), closing on the moving
/// obstacle nearest to `b` at time `t` by its own motion? Measured with the obstacle held where it is
/// at `t`: if the vehicle's own displacement brought it nearer, the contact is the vehicle's doing.
fn driving_into(traffic: &Traffic, s: &State, a: (f64, f64), b: (f64, f64), t: f64) -> bool {
    let moving = s.velocity.vx.abs() + s.velocity.vy.abs() > 1e-9 || a != b;
    moving && traffic.nearest(b.0, b.1, t).is_some_and(|m| m.distance(b.0, b.1, t) < m.distance(a.0, a.1, t) - 1e-9)
}
