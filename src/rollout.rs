//! Rollouts: a candidate command held over the prediction horizon through the vehicle's response
//! model, and the braking check that decides whether a candidate is admissible.

use crate::vehicle::{Command, Pose, Response, State, Velocity, braking_distance_bound};
use crate::world::{ClearanceField, segment_clearance};

/// Clearance answers are refined to within this (m) where they matter.
const CLEARANCE_TOL: f64 = 0.05;
/// Braking is given up on (inadmissible) after this long without coming to rest, s.
const MAX_BRAKING_TIME: f64 = 60.0;

/// Where a target is and how close counts as reached.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// World position, m.
    pub position: [f64; 2],
    /// Reached when the vehicle's centre is within this distance, m (the paper's R_t).
    #[serde(default = "default_goal_radius")]
    pub radius: f64,
}

fn default_goal_radius() -> f64 {
    5.0
}

impl Goal {
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        self.distance_squared(x, y).sqrt()
    }
    pub fn distance_squared(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (self.position[0] - x, self.position[1] - y);
        dx * dx + dy * dy
    }
}

/// What the objective needs to know about one held command.
#[derive(Clone, Copy, Debug)]
pub struct Rollout {
    pub command: Command,
    /// State at the end of the horizon, or where the rollout entered the goal radius.
    pub end: State,
    /// State after one control period: where the braking check starts.
    pub first: Pose,
    /// Smallest footprint clearance along the rollout, m (a lower bound; negative = contact).
    pub min_clearance: f64,
    /// Time (s) at which the rollout entered the goal radius, if it did.
    pub arrival: Option<f64>,
}

/// Everything a rollout needs that does not change between candidates of one cycle.
pub struct RolloutSetup<'a> {
    pub response: &'a Response,
    pub field: &'a ClearanceField,
    pub goal: &'a Goal,
    pub steps: usize,
    /// Clearances at or above this (m, footprint to surface) are not refined: no term looks farther.
    pub enough: f64,
    /// End the rollout where it enters the goal radius (the flight would end there).
    pub stop_at_goal: bool,
}

impl RolloutSetup<'_> {
    /// Hold `command` from `start` for the horizon. `record` receives every predicted state;
    /// `scratch` is reused between calls to keep the hot loop off the allocator.
    ///
    /// The smallest clearance is found by branch and bound: the field at every step's end gives an
    /// upper bound of the minimum, and only segments whose Lipschitz lower bound falls below it are
    /// bisected, so the refinement costs a few lookups at the closest approach instead of many on every
    /// segment.
    pub fn run(
        &self,
        start: &Pose,
        start_lb: f64,
        command: &Command,
        scratch: &mut Vec<[f64; 3]>,
        record: impl FnMut(&State),
    ) -> Rollout {
        let mut pose = *start;
        self.evaluate(start, start_lb, command, scratch, record, |_| {
            pose = self.response.step(&pose, command);
            pose
        })
    }

    /// [`run`](Self::run) with the states supplied by `next(k)` (the pose after step `k`, 1-based):
    /// the planner feeds it from tables shared between candidates (see `fan`).
    pub fn evaluate(
        &self,
        start: &Pose,
        start_lb: f64,
        command: &Command,
        scratch: &mut Vec<[f64; 3]>,
        mut record: impl FnMut(&State),
        mut next_pose: impl FnMut(usize) -> Pose,
    ) -> Rollout {
        let radius = self.response.vehicle.radius;
        let field = self.field;
        let mut pose = *start;
        let mut first = *start;
        let mut arrival = None;
        let cap = self.enough + radius;
        // Smallest centre distance at a step end so far: an upper bound of the rollout's minimum.
        let mut best = start_lb;
        // The last looked-up distance and the path flown since: by the Lipschitz bound, no lookup is
        // needed while `anchor - flown` stays above the smallest distance seen so far (it cannot
        // lower the minimum) or above `cap` (where every term is saturated anyway).
        let (mut anchor, mut flown) = (start_lb, 0.0);
        scratch.clear();
        scratch.push([start.state.x, start.state.y, start_lb]);
        for k in 1..=self.steps {
            let next = next_pose(k);
            let v = &next.state.velocity;
            flown += (v.vx.abs() + v.vy.abs()) * self.response.dt;
            let here = if anchor - flown > best.min(cap) {
                anchor - flown
            } else {
                (anchor, flown) = (field.lower_bound(next.state.x, next.state.y), 0.0);
                anchor
            };
            scratch.push([next.state.x, next.state.y, here]);
            best = best.min(here);
            record(&next.state);
            if k == 1 {
                first = next;
            }
            pose = next;
            if here <= radius {
                break;
            }
            if self.goal.distance_squared(next.state.x, next.state.y) <= self.goal.radius * self.goal.radius {
                arrival = Some(k as f64 * self.response.dt);
                if self.stop_at_goal {
                    break;
                }
            }
        }
        // No refinement can go above the smallest sampled value (`target`); a segment is bisected
        // only if its Lipschitz bound could lie more than the tolerance below it. Every number
        // folded into `low` is a lower bound, so the answer stays one, within the tolerance.
        let lb = |x: f64, y: f64| field.lower_bound(x, y);
        let target = best.min(cap);
        let mut low = target;
        if best > radius {
            for w in scratch.windows(2) {
                let ([ax, ay, da], [bx, by, db]) = (w[0], w[1]);
                let len2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay);
                // Most segments are clearly above the target: (da + db - len) / 2 >= target, tested
                // without a square root; they cannot change `low`.
                let spare = da + db - 2.0 * target;
                if da.min(db) >= target && spare >= 0.0 && spare * spare >= len2 {
                    continue;
                }
                let cheap = da.min(db).min(0.5 * (da + db - len2.sqrt()));
                let seg = if cheap >= target - CLEARANCE_TOL {
                    cheap
                } else {
                    segment_clearance(&lb, (ax, ay), (bx, by), da, db, target - CLEARANCE_TOL, CLEARANCE_TOL)
                };
                low = low.min(seg);
                if low <= radius {
                    break;
                }
            }
        } else {
            low = best;
        }
        Rollout { command: *command, end: pose.state, first, min_clearance: low - radius, arrival }
    }

    /// Can the vehicle, from `from`, brake to rest with the stop command without its footprint touching
    /// anything? Exact for the response model (it is the model, stepped), with an early "yes" once the
    /// clearance exceeds a bound on the remaining braking distance.
    pub fn can_stop(&self, from: &Pose) -> bool {
        let radius = self.response.vehicle.radius;
        let field = self.field;
        let lb = |x: f64, y: f64| field.lower_bound(x, y);
        let max_steps = (MAX_BRAKING_TIME / self.response.dt).ceil() as usize;
        let mut pose = *from;
        let mut here = lb(pose.state.x, pose.state.y);
        for _ in 0..max_steps {
            if here - radius <= 0.0 {
                return false;
            }
            let v = &pose.state.velocity;
            if *v == Velocity::ZERO || here - radius > braking_distance_bound(&self.response.vehicle, v, self.response.dt) {
                return true;
            }
            let next = self.response.step(&pose, &Velocity::ZERO);
            let there = lb(next.state.x, next.state.y);
            let seg = segment_clearance(
                &lb,
                (pose.state.x, pose.state.y),
                (next.state.x, next.state.y),
                here,
                there,
                radius + 1e-6,
                CLEARANCE_TOL,
            );
            if seg - radius <= 0.0 {
                return false;
            }
            pose = next;
            here = there;
        }
        false
    }
}
