//! The closed loop: plan every control period, hold the command for that period through
//! the response model, referee the flown segment with the exact distance, and stop with an outcome.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::planner::{PlanStatus, Planner};
use crate::rollout::Goal;
use crate::vehicle::{Command, Pose, State};
use crate::world::{ClearanceField, Traffic, World, segment_clearance};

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
        Budget { max_time, stall_window: crate::scaling::stall_window(vehicle), stall_progress: crate::scaling::stall_progress(vehicle) }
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

/// Fly from `start` to `goal` within `budget`. `cancel`, when set, ends the flight at the next cycle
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
    goal: &Goal,
    budget: Budget,
    cancel: Option<&AtomicBool>,
    clock: Clock,
) -> Flight {
    let Budget { max_time, stall_window, stall_progress } = budget;
    let dt = planner.params.dt;
    let radius = planner.vehicle().radius;
    let exact = |x: f64, y: f64| world.distance(x, y);
    let max_steps = (max_time / dt).round() as usize;

    let mut pose = Pose::new(*start);
    let mut here = exact(start.x, start.y).min(traffic.distance(start.x, start.y, 0.0));
    let mut steps = Vec::with_capacity(max_steps + 1);
    let mut path_length = 0.0;
    let mut min_clearance = here - radius;
    // (time, distance) whenever the best distance to the target improved.
    let mut best = (0.0, goal.distance(start.x, start.y));
    let mut outcome = Outcome::Timeout;

    for k in 0..=max_steps {
        let t = k as f64 * dt;
        let s = pose.state;
        let d = goal.distance(s.x, s.y);
        let mut record = Step {
            t,
            state: s,
            command: steps.last().map_or(Command::ZERO, |p: &Step| p.command),
            terms: Default::default(),
            total: 0.0,
            evaluated: 0,
            admissible: 0,
            status: PlanStatus::Ok,
            clearance: here - radius,
            plan_time_us: 0,
        };
        if here - radius <= 0.0 {
            outcome = Outcome::Collided;
        } else if d <= goal.radius {
            outcome = Outcome::Reached;
        } else if t - best.0 >= stall_window {
            outcome = Outcome::Stalled;
        } else if k == max_steps {
            outcome = Outcome::Timeout;
        } else if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            outcome = Outcome::Cancelled;
        } else {
            let began = clock();
            let plan = planner.plan_among(&s, goal, field, traffic, t, false);
            record.plan_time_us = clock().saturating_sub(began);
            record.command = plan.command;
            record.terms = plan.score.terms;
            record.total = plan.score.total;
            record.evaluated = plan.evaluated;
            record.admissible = plan.admissible;
            record.status = plan.status;

            let next = planner.response.step(&pose, &plan.command);
            let (a, b) = ((s.x, s.y), (next.state.x, next.state.y));
            let still = exact(b.0, b.1);
            let there = still.min(traffic.distance(b.0, b.1, t + dt));
            // Refine only where this segment could lower the flight's minimum (or touch).
            let enough = (min_clearance + radius).max(radius);
            let seg_still = segment_clearance(&exact, a, b, exact(a.0, a.1), still, enough, 0.01);
            let seg_moving = traffic.segment_clearance(a, t, b, t + dt, enough, 0.01);
            let seg = seg_still.min(seg_moving);
            min_clearance = min_clearance.min(seg - radius);
            path_length += (next.state.x - s.x).hypot(next.state.y - s.y);
            let nd = goal.distance(next.state.x, next.state.y);
            if nd < best.1 - stall_progress {
                best = (t + dt, nd);
            }
            steps.push(record);
            pose = next;
            here = there;
            if seg - radius <= 0.0 {
                // The contact happened inside this segment: record where the flight ended.
                outcome = if seg_still - radius <= 0.0 || driving_into(traffic, &s, a, b, t + dt) { Outcome::Collided } else { Outcome::Struck };
                steps.push(Step { t: t + dt, state: pose.state, clearance: here - radius, ..steps.last().unwrap().clone() });
                break;
            }
            continue;
        }
        steps.push(record);
        break;
    }
    let time = steps.last().map_or(0.0, |s| s.t);
    Flight { outcome, time, path_length, min_clearance, steps }
}

/// Was the vehicle, flying from `a` to `b` (in state `s` at the segment's start), closing on the moving
/// obstacle nearest to `b` at time `t` by its own motion? Measured with the obstacle held where it is
/// at `t`: if the vehicle's own displacement brought it nearer, the contact is the vehicle's doing.
fn driving_into(traffic: &Traffic, s: &State, a: (f64, f64), b: (f64, f64), t: f64) -> bool {
    let moving = s.velocity.vx.abs() + s.velocity.vy.abs() > 1e-9 || a != b;
    moving && traffic.nearest(b.0, b.1, t).is_some_and(|m| m.distance(b.0, b.1, t) < m.distance(a.0, a.1, t) - 1e-9)
}
