//! Objective terms ("critics", after nav2's DWB controller). Each critic scores one rollout in [0, 1]
//! for one reason; the planner only weights and adds them (paper Eq. 8) and knows none of them.
//! A new term is a new file here and a `Term` in `objective::COMPOSITIONS`, which gives it its
//! name on the wire and its default weight (docs/critics.md).

mod arrival;
mod body_axes;
mod distance;
mod heading;
mod hysteresis;
#[cfg(test)]
mod probe;
mod turn_circle;
mod velocity;

pub use arrival::{Arrival, capped_then_free, least_time};
pub use distance::{Clearance, EscapeClearance, PaperDistance};
pub use heading::{Heading, PaperHeading};
pub use hysteresis::Hysteresis;
#[cfg(test)]
pub use probe::Probe;
pub use velocity::{PaperVelocity, Progress};

use crate::rollout::{Goal, Rollout};
use crate::vehicle::{State, Vehicle};

/// What a critic may look at besides the rollout: the cycle's starting point and the task.
pub struct CycleContext<'a> {
    pub state: &'a State,
    pub goal: &'a Goal,
    pub vehicle: &'a Vehicle,
    /// Prediction horizon, s.
    pub horizon: f64,
    /// Distance from the current position to the target, m.
    pub distance_to_goal: f64,
}

/// One term of the objective. Its name and weight are the registry's (`objective::Term`), not its own,
/// so that one critic can serve under the name of the job it does.
pub trait Critic: Send + Sync {
    /// Called once per cycle before any rollout is scored: for what depends only on the cycle.
    fn prepare(&mut self, _cx: &CycleContext) {}
    /// The term's value for one rollout, higher is better: in [0, 1], or any finite value if
    /// `normalise` maps it there.
    fn score(&self, cx: &CycleContext, rollout: &Rollout) -> f64;
    /// Called with the term's values for every rollout of a cycle, to place them relative to each
    /// other; the results must lie in [0, 1]. `eligible` marks the rollouts the planner may choose
    /// (clear of obstacles): a relative term measures against the best of those, not against a
    /// command that will never be flown. Most terms are absolute and leave the values as they are.
    fn normalise(&self, _values: &mut [f64], _eligible: &[bool]) {}
}

/// Bearing (rad, from north, clockwise) from one point to another.
pub fn bearing(from: (f64, f64), to: [f64; 2]) -> f64 {
    (to[1] - from.1).atan2(to[0] - from.0)
}

#[cfg(test)]
pub(crate) mod tests {
    use crate::rollout::{Goal, Rollout};
    use crate::vehicle::{Pose, State, Vehicle, Velocity};

    /// Vehicle at the origin heading north, target 100 m north.
    pub fn context() -> (State, Goal, Vehicle) {
        let state = State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::ZERO };
        (state, Goal { position: [100.0, 0.0], radius: 5.0, then: None }, Vehicle::default())
    }

    pub fn rollout_ending_at(x: f64, y: f64, heading: f64) -> Rollout {
        let end = State { x, y, heading, velocity: Velocity::ZERO };
        Rollout {
            command: Velocity::ZERO,
            end,
            duration: 5.0,
            first: Pose::new(end),
            first_clear: true,
            min_clearance: 10.0,
            escape_clearance: 10.0,
            arrival: None,
            proximity: 0.0,
            straightened: false,
            cut: false,
            halfway: None,
        }
    }
}
