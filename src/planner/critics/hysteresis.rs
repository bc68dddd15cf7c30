//! Hysteresis: on a symmetric blockage, keep going round the side already chosen.

use super::{Critic, CycleContext};
use crate::rollout::Rollout;

/// 1 when the candidate keeps the sign of the current lateral speed and of the current turn rate (a
/// zero on either side agrees with anything), 0.5 when it keeps one of them, 0 when it reverses both.
/// Reads the side from the vehicle's current velocity, so it needs no memory between requests.
/// Without it the planner alternated sides each cycle in front of a wall and stalled (measured on a prototype).
pub struct Hysteresis;

fn keeps(current: f64, candidate: f64) -> bool {
    current * candidate >= 0.0
}

impl Critic for Hysteresis {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        let v = &cx.state.velocity;
        let kept = keeps(v.vy, r.command.vy) as u8 + keeps(v.omega, r.command.omega) as u8;
        kept as f64 / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::critics::tests::{context, rollout_ending_at};
    use crate::vehicle::Velocity;

    #[test]
    fn rewards_keeping_the_side() {
        let (mut state, goal, vehicle) = context();
        state.velocity = Velocity::new(5.0, 1.0, -0.1);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        r.command = Velocity::new(5.0, 2.0, -0.2);
        assert_eq!(Hysteresis.score(&cx, &r), 1.0);
        r.command = Velocity::new(5.0, -2.0, -0.2);
        assert_eq!(Hysteresis.score(&cx, &r), 0.5);
        r.command = Velocity::new(5.0, -2.0, 0.2);
        assert_eq!(Hysteresis.score(&cx, &r), 0.0);
        r.command = Velocity::new(5.0, 0.0, 0.0);
        assert_eq!(Hysteresis.score(&cx, &r), 1.0);
    }
}
