//! When the hybrid planner leaves its non-holonomic subset: a side-step that gives up forward speed
//! is begun only where the arrival estimate says it arrives clearly sooner than the best forward
//! command of the same cycle. Every other side-step ranks behind every forward command (it is
//! *deferred*, `Score::deferred`), so the hybrid flies as its non-holonomic subset would unless the
//! side-step pays in time.
//!
//! Why: scored like any command, the hybrid began side-steps that bought the distance term a few
//! centimetres between posts at the cost of time the arrival term saw (0.8 s behind the cycle's
//! soonest, traced), and a side-step once begun was held for many cycles at the transition speed
//! (half the robot's top speed): it arrived 0.5-2 s after its non-holonomic subset (posts family;
//! README, "A side-step must arrive sooner"). A side-step already under way (lateral speed above
//! `Vehicle::trc_exit_speed`) and one that keeps or gains forward speed (a multirotor, v_c = vx_max,
//! side-steps at full speed) are scored as before.
//!
//! Safety does not move: deferral reorders candidates, and the braking check still passes on each.

use crate::critics::CycleContext;
use crate::objective::Score;
use crate::rollout::Rollout;

/// How much higher (in the arrival term's value, 1 / (1 + 0.5 x) for x horizons behind the cycle's
/// soonest) a side-step's arrival must be than the best forward command's: 0.03, about 0.06 of a
/// horizon (0.3 s at 5 s). Chosen on development seeds 5 and 72 among 0, 0.02, 0.03 and 0.05
/// (README, "A side-step must arrive sooner").
pub const MARGIN: f64 = 0.03;

/// Does `command` begin a side-step from `cx`'s state that gives up forward speed?
fn begins_slowing_side_step(cx: &CycleContext, r: &Rollout) -> bool {
    let v = &cx.state.velocity;
    r.command.vy != 0.0 && v.vy.abs() <= cx.vehicle.trc_exit_speed() && r.command.vx < v.vx
}

/// Mark as deferred every rollout of the cycle that begins a slowing side-step without arriving
/// `MARGIN` sooner (by term `arrival` of the scores) than the best-scoring clear forward command
/// (vy = 0), and clear the mark on every other. Where there is no clear forward command nothing is
/// deferred.
pub fn defer(cx: &CycleContext, rollouts: &mut [(Rollout, Score)], eligible: &[bool], arrival: usize) {
    let bar = rollouts
        .iter()
        .zip(eligible)
        .filter(|((r, _), e)| **e && r.command.vy == 0.0)
        .map(|((_, s), _)| s)
        .max_by(|a, b| a.total.total_cmp(&b.total))
        .map(|s| s.terms[arrival] + MARGIN);
    for (r, s) in rollouts.iter_mut() {
        s.deferred = bar.is_some_and(|bar| begins_slowing_side_step(cx, r) && s.terms[arrival] < bar);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::critics::tests::{context, rollout_ending_at};
    use crate::vehicle::Velocity;

    fn scored(command: Velocity, arrival: f64, total: f64) -> (Rollout, Score) {
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        r.command = command;
        let mut s = Score { total, ..Score::default() };
        s.terms[0] = arrival;
        (r, s)
    }

    #[test]
    fn a_side_step_from_forward_flight_must_arrive_sooner_by_the_margin() {
        let (mut state, goal, vehicle) = context();
        state.velocity = Velocity::new(20.0, 0.0, 0.0);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        let mut rollouts = vec![
            // The best forward command, and a worse one (its arrival does not set the bar).
            scored(Velocity::new(20.0, 0.0, 0.0), 0.95, 1.9),
            scored(Velocity::new(25.0, 0.0, 0.0), 1.0, 1.5),
            // Side-steps at the transition speed: better total, too little sooner; sooner by the margin.
            scored(Velocity::new(15.0, 3.0, 0.0), 0.97, 2.0),
            scored(Velocity::new(15.0, -3.0, 0.0), 0.99, 1.95),
        ];
        defer(&cx, &mut rollouts, &[true; 4], 0);
        let deferred: Vec<bool> = rollouts.iter().map(|(_, s)| s.deferred).collect();
        assert_eq!(deferred, [false, false, true, false]);

        // No clear forward command: nothing to compare with, nothing deferred (the mark just set
        // is cleared).
        defer(&cx, &mut rollouts, &[false, false, true, true], 0);
        assert!(rollouts.iter().all(|(_, s)| !s.deferred));

        // Under way already, or not slowing down: scored as it is.
        state.velocity = Velocity::new(15.0, 1.0, 0.0);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        defer(&cx, &mut rollouts, &[true; 4], 0);
        assert!(rollouts.iter().all(|(_, s)| !s.deferred));
        state.velocity = Velocity::new(10.0, 0.0, 0.0);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        defer(&cx, &mut rollouts, &[true; 4], 0);
        assert!(rollouts.iter().all(|(_, s)| !s.deferred));
    }
}
