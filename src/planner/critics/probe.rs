//! A test-only critic that follows the steps of docs/critics.md, so that a test can see a
//! term registered in one place reach the weights, the evaluation map and `GET /v1/objectives`.

use super::{Critic, CycleContext};
use crate::rollout::Rollout;

/// Forward speed of the command over the vehicle's top speed: a value every candidate has and a
/// test can predict.
pub struct Probe;

impl Critic for Probe {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        (r.command.vx / cx.vehicle.vx_max).clamp(0.0, 1.0)
    }
}
