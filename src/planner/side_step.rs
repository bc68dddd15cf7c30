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
//! docs/decisions.md, "A side-step must arrive sooner"). "Gives up forward speed" counts the speed above the
//! transition speed too: TRC holds a side-stepping vehicle at or below v_c until its lateral speed
//! has died out, and a vehicle that began its side-steps from below v_c (where they cost it no
//! speed it had) crabbed along its path at v_c for whole flights, 10-25 % behind its
//! non-holonomic subset (random vehicles with slow yaw; docs/reproduction.md, "Known stalls and weaknesses").
//! A side-step already under way (lateral speed above `Vehicle::trc_exit_speed`), and one that
//! gives up nothing (a multirotor, v_c = vx_max, side-steps at full speed, not slowing down), are
//! scored as before.
//!
//! Safety does not move: deferral reorders candidates, and the braking check still passes on each.

use crate::critics::CycleContext;
use crate::objective::Score;
use crate::rollout::Rollout;

/// How much higher (in the arrival term's value, 1 / (1 + 0.5 x) for x horizons behind the cycle's
/// soonest) a side-step's arrival must be than the best forward command's: 0.03, about 0.06 of a
/// horizon (0.3 s at 5 s). Chosen on development seeds 5 and 72 among 0, 0.02, 0.03 and 0.05
/// (docs/decisions.md, "A side-step must arrive sooner").
pub const MARGIN: f64 = 0.03;

/// Does `command` begin a side-step from `cx`'s state that gives up forward speed: the speed it
/// has, or the speed above the transition speed it could fly at, which TRC holds it below until
/// the lateral speed has died out?
fn begins_costly_side_step(cx: &CycleContext, r: &Rollout) -> bool {
    let (v, car) = (&cx.state.velocity, cx.vehicle);
    let gives_up_speed = r.command.vx < v.vx || car.transition_speed < car.vx_max;
    r.command.vy != 0.0 && v.vy.abs() <= car.trc_exit_speed() && gives_up_speed
}

/// Mark as deferred every rollout of the cycle that begins such a side-step without arriving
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
        s.deferred = bar.is_some_and(|bar| begins_costly_side_step(cx, r) && s.terms[arrival] < bar);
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

        // Under way already: scored as it is.
        state.velocity = Velocity::new(15.0, 1.0, 0.0);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        defer(&cx, &mut rollouts, &[true; 4], 0);
        assert!(rollouts.iter().all(|(_, s)| !s.deferred));
        // From below the transition speed, speeding up to it: the side-step still gives up the
        // speed above it (15 to 30 m/s), and must arrive sooner all the same.
        state.velocity = Velocity::new(10.0, 0.0, 0.0);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        defer(&cx, &mut rollouts, &[true; 4], 0);
        let deferred: Vec<bool> = rollouts.iter().map(|(_, s)| s.deferred).collect();
        assert_eq!(deferred, [false, false, true, false]);
        // A multirotor's TRC holds it below nothing (transition speed = top speed): not slowing
        // down, it gives up no speed.
        let multirotor = crate::vehicle::Vehicle { vx_max: 15.0, ..vehicle.clone() };
        let cx =
            CycleContext { state: &state, goal: &goal, vehicle: &multirotor, horizon: 5.0, distance_to_goal: 100.0 };
        defer(&cx, &mut rollouts, &[true; 4], 0);
        assert!(rollouts.iter().all(|(_, s)| !s.deferred));
    }
}
