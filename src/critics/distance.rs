//! Distance: keep clear of obstacles along the rollout.

use super::{Critic, CycleContext};
use crate::rollout::Rollout;

/// Paper Eq. 11 as we read it: the smallest clearance along the rollout over the obstacle
/// influence distance R_max, clamped to [0, 1].
pub struct PaperDistance {
    pub influence: f64,
}

impl Critic for PaperDistance {
    fn score(&self, _: &CycleContext, r: &Rollout) -> f64 {
        (r.min_clearance / self.influence).clamp(0.0, 1.0)
    }
}

/// The same shape with a scale of about a corridor's usable half-width (`clearance_scale`, default
/// 4 m) instead of R_max = 30 m, which repelled every mode from walls 30 m away (the third failure mechanism,
/// mechanism 3).
pub struct Clearance {
    pub scale: f64,
}

impl Critic for Clearance {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        PaperDistance { influence: self.scale }.score(cx, r)
    }
}

/// The default objective's clearance: the smallest escape clearance along the rollout (see
/// `rollout::Escape`) over `scale`, clamped to [0, 1]. Scoring the plain smallest clearance of a 5 s
/// constant-command rollout, most of which is never flown, punished every speed above a crawl: a
/// vehicle in open air with the nearest obstacle 7 m away slowed to a stop.
pub struct EscapeClearance {
    pub scale: f64,
}

impl Critic for EscapeClearance {
    fn score(&self, _: &CycleContext, r: &Rollout) -> f64 {
        (r.escape_clearance / self.scale).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::critics::tests::{context, rollout_ending_at};

    #[test]
    fn eq_11_at_its_edges() {
        let (state, goal, vehicle) = context();
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        let paper = PaperDistance { influence: 30.0 };
        r.min_clearance = 15.0;
        assert!((paper.score(&cx, &r) - 0.5).abs() < 1e-12);
        r.min_clearance = 45.0;
        assert_eq!(paper.score(&cx, &r), 1.0);
        r.min_clearance = -0.1;
        assert_eq!(paper.score(&cx, &r), 0.0);
        r.min_clearance = 2.0;
        assert!((Clearance { scale: 4.0 }.score(&cx, &r) - 0.5).abs() < 1e-12);
    }
}
