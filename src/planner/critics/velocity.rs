//! Velocity: reward getting to the target quickly.

use super::{Critic, CycleContext};
use crate::rollout::Rollout;

/// Paper Eq. 10: |v| / vx_max away from the target, 1 - |v| / vx_max inside its radius.
pub struct PaperVelocity;

impl Critic for PaperVelocity {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        let ratio = (r.command.speed() / cx.vehicle.vx_max).min(1.0);
        if cx.distance_to_goal > cx.goal.radius { ratio } else { 1.0 - ratio }
    }
}

/// Signed progress toward the target per unit time, relative to the best possible (vx_max), mapped
/// from [-1, 1] to [0, 1] (0.5 = no progress). Replaces raw speed (the first failure mechanism:
/// docs/planner.md, "The progress and paper objectives"): sideways speed earns nothing unless it
/// brings the target nearer, and flying at a wall scores below hovering once the rollout turns
/// away. A rollout that arrives counts its approach over its arrival time.
pub struct Progress;

impl Critic for Progress {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        let (gained, time) = match r.arrival {
            Some(t) => (cx.distance_to_goal - cx.goal.distance(r.end.x, r.end.y), t),
            None => (cx.distance_to_goal - cx.goal.distance(r.end.x, r.end.y), cx.horizon),
        };
        let rate = gained / (time * cx.vehicle.vx_max);
        0.5 + 0.5 * rate.clamp(-1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::critics::tests::{context, rollout_ending_at};
    use crate::vehicle::Velocity;

    #[test]
    fn eq_10_inside_and_outside_the_target_radius() {
        let (state, goal, vehicle) = context();
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        r.command = Velocity::new(15.0, 0.0, 0.0);
        let far = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        assert!((PaperVelocity.score(&far, &r) - 0.5).abs() < 1e-12);
        r.command = Velocity::new(30.0, 0.0, 0.0);
        assert!((PaperVelocity.score(&far, &r) - 1.0).abs() < 1e-12);
        let near = CycleContext { distance_to_goal: 4.0, ..far };
        assert!(PaperVelocity.score(&near, &r).abs() < 1e-12);
        // Pure side-step speed counts in the paper's term: 5 / 30.
        r.command = Velocity::new(0.0, 5.0, 0.0);
        assert!((PaperVelocity.score(&far, &r) - 5.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn progress_is_signed_and_saturates() {
        let (state, goal, vehicle) = context();
        // Goal at (100, 0); start at the origin.
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        assert!((Progress.score(&cx, &rollout_ending_at(0.0, 0.0, 0.0)) - 0.5).abs() < 1e-12, "hover: no progress");
        // 75 m in 5 s is half of vx_max: 0.75.
        assert!((Progress.score(&cx, &rollout_ending_at(75.0, 0.0, 0.0)) - 0.75).abs() < 1e-12);
        assert!((Progress.score(&cx, &rollout_ending_at(-75.0, 0.0, 0.0)) - 0.25).abs() < 1e-12);
        // Sideways 25 m: the target is hypot(100, 25) = 103.08 m away, a loss.
        assert!(Progress.score(&cx, &rollout_ending_at(0.0, 25.0, 0.0)) < 0.5);
        // Arriving early scores by its own time: 96 m in 4 s = 24 m/s = 0.8 of vx_max -> 0.9.
        let mut r = rollout_ending_at(96.0, 0.0, 0.0);
        r.arrival = Some(4.0);
        assert!((Progress.score(&cx, &r) - 0.9).abs() < 1e-9);
    }
}
