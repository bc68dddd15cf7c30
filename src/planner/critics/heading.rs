//! Heading: is the vehicle, at the end of the rollout, pointing at the target?

use super::{Critic, CycleContext, bearing};
use crate::rollout::Rollout;
use crate::vehicle::wrap_angle;
use std::f64::consts::PI;

/// Paper Eq. 9: 1 - |psi_tn - psi| / pi at the rollout's end, wrapped so that pointing away scores 0.
pub struct PaperHeading;

impl Critic for PaperHeading {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        let psi_tn = bearing((r.end.x, r.end.y), cx.goal.position);
        1.0 - wrap_angle(psi_tn - r.end.heading).abs() / PI
    }
}

/// Eq. 9, except that a rollout that enters the target radius has arrived and scores 1: a fast
/// rollout that overflies the target would otherwise end pointing past it and score near 0
/// (the second failure mechanism of the literal objective: docs/planner.md, "The progress and
/// paper objectives").
pub struct Heading;

impl Critic for Heading {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        if r.arrival.is_some() { 1.0 } else { PaperHeading.score(cx, r) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::critics::tests::{context, rollout_ending_at};

    #[test]
    fn eq_9_at_its_edges() {
        let (state, goal, vehicle) = context();
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        // Target due north of the end point (goal at (100, 0)).
        assert!((PaperHeading.score(&cx, &rollout_ending_at(0.0, 0.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!(PaperHeading.score(&cx, &rollout_ending_at(0.0, 0.0, PI)).abs() < 1e-12);
        assert!((PaperHeading.score(&cx, &rollout_ending_at(0.0, 0.0, -PI / 2.0)) - 0.5).abs() < 1e-12);
        // 350 degrees off one way is 10 degrees the other: wrapped.
        let h = PaperHeading.score(&cx, &rollout_ending_at(0.0, 0.0, 350f64.to_radians()));
        assert!((h - (1.0 - 10.0 / 180.0)).abs() < 1e-9);
    }

    #[test]
    fn arrival_scores_full_heading() {
        let (state, goal, vehicle) = context();
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        let mut r = rollout_ending_at(110.0, 0.0, 0.0);
        assert!(Heading.score(&cx, &r) < 0.01, "past the target and pointing away");
        r.arrival = Some(4.0);
        assert_eq!(Heading.score(&cx, &r), 1.0);
    }
}
