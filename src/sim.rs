//! The closed loop: plan every control period, hold the command for that period through
//! the response model, referee the flown segment with the exact distance, and stop with an outcome.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::planner::{PlanStatus, Planner};
use crate::rollout::Goal;
use crate::vehicle::{Command, Pose, State};
use crate::world::{ClearanceField, World, segment_clearance};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Within the goal radius.
    Reached,
    /// The footprint touched an obstacle or left the bounds (a planner bug: tests show it never happens).
    Collided,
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
/// with [`Outcome::Cancelled`]; `clock` times the planning cycles.
pub fn simulate(
    planner: &mut Planner,
    world: &World,
    field: &ClearanceField,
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
    let mut here = exact(start.x, start.y);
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
            let plan = planner.plan(&s, goal, field, false);
            record.plan_time_us = clock().saturating_sub(began);
            record.command = plan.command;
            record.terms = plan.score.terms;
            record.total = plan.score.total;
            record.evaluated = plan.evaluated;
            record.admissible = plan.admissible;
            record.status = plan.status;

            let next = planner.response.step(&pose, &plan.command);
            let there = exact(next.state.x, next.state.y);
            // Refine only where this segment could lower the flight's minimum (or touch).
            let enough = (min_clearance + radius).max(radius);
            let seg = segment_clearance(&exact, (s.x, s.y), (next.state.x, next.state.y), here, there, enough, 0.01);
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
                outcome = Outcome::Collided;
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
