//! Holding still at rest among obstacles that do not move is a fixed point of the closed loop: the
//! planner is deterministic and keeps no memory between cycles, so the next cycle starts from the
//! same state on the same map, chooses the same command, and the vehicle never leaves. Its arrival
//! estimate ("one horizon lost") is wrong by all the time that follows. So where nothing moves,
//! the hold at rest is *deferred* (`Score::deferred`): ranked behind every candidate that is not,
//! flown only where no other command can still stop.
//!
//! Why: a vehicle at rest 4.5 m from the nearest obstacle and 183 m from its target held still for
//! good because every command that moved passed some obstacle nearer than the distance term
//! asks for (its 0.17 more in that term outweighed 0.15 less in arrival); a random vehicle,
//! holonomic, on an S-passage map (docs/decisions.md, "A hold at rest is a fixed point").
//!
//! Among moving obstacles or other aircraft (`Traffic::is_empty` false) waiting can make room, so
//! the hold is scored like any command; inside the target's disc holding still is what was asked.
//! Safety does not move: deferral reorders candidates, and the braking check still passes on each.

use crate::objective::Score;
use crate::rollout::Rollout;
use crate::vehicle::{Vehicle, Velocity};

/// Below this fraction of the top speed (forward, lateral, and the turn rate's fraction of its
/// limit) a vehicle counts as at rest: the lags let speed decay toward zero without reaching it.
const AT_REST: f64 = 1e-3;

/// Is `v` at rest for `vehicle`?
fn at_rest(vehicle: &Vehicle, v: &Velocity) -> bool {
    v.vx.abs() <= AT_REST * vehicle.vx_max
        && v.vy.abs() <= AT_REST * vehicle.vx_max
        && v.omega.abs() <= AT_REST * vehicle.omega_max
}

/// Defer the zero command of a cycle that starts at rest. Call only where nothing moves and the
/// vehicle is short of its target.
pub fn defer(vehicle: &Vehicle, state: &Velocity, rollouts: &mut [(Rollout, Score)]) {
    if !at_rest(vehicle, state) {
        return;
    }
    for (r, s) in rollouts.iter_mut() {
        if r.command == Velocity::ZERO {
            s.deferred = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::critics::tests::rollout_ending_at;

    fn scored(command: Velocity) -> (Rollout, Score) {
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        r.command = command;
        (r, Score::default())
    }

    #[test]
    fn only_the_hold_from_rest_is_deferred() {
        let vehicle = Vehicle::default();
        let mut rollouts =
            vec![scored(Velocity::ZERO), scored(Velocity::new(1.0, 0.0, 0.0)), scored(Velocity::new(0.0, 0.0, 0.1))];
        defer(&vehicle, &Velocity::new(0.01, 0.0, 0.0), &mut rollouts);
        let deferred: Vec<bool> = rollouts.iter().map(|(_, s)| s.deferred).collect();
        assert_eq!(deferred, [true, false, false]);
        // Still slowing down (0.1 m/s): holding still is a real choice, the next state differs.
        let mut rollouts = vec![scored(Velocity::ZERO)];
        defer(&vehicle, &Velocity::new(0.1, 0.0, 0.0), &mut rollouts);
        assert!(!rollouts[0].1.deferred);
        // Turning on the spot is not at rest.
        defer(&vehicle, &Velocity::new(0.0, 0.0, 0.05), &mut rollouts);
        assert!(!rollouts[0].1.deferred);
    }
}
