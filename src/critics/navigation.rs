//! Heading and progress measured along the shortest obstacle-free path (the navigation function of
//! `world::CostToGo`) instead of the straight line: behind a wall, the way round its end earns
//! progress, where straight-line progress pays nothing for it (the local minima of the suite).

use std::sync::Arc;

use super::{Critic, CycleContext, PaperHeading, Progress};
use crate::rollout::Rollout;
use crate::vehicle::wrap_angle;
use crate::world::CostToGo;
use std::f64::consts::PI;

/// Like `Heading`, toward the direction the shortest path leaves the rollout's end.
pub struct PathHeading(pub Arc<CostToGo>);

impl Critic for PathHeading {
    fn name(&self) -> &'static str {
        "heading"
    }
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        if r.arrival.is_some() {
            return 1.0;
        }
        match self.0.descent(r.end.x, r.end.y) {
            Some(way) => 1.0 - wrap_angle(way - r.end.heading).abs() / PI,
            None => PaperHeading.score(cx, r),
        }
    }
}

/// Like `Progress`, with distances along the shortest path; straight-line where the path is unknown.
pub struct PathProgress(pub Arc<CostToGo>);

impl Critic for PathProgress {
    fn name(&self) -> &'static str {
        "velocity"
    }
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        let (from, to) = (self.0.at(cx.state.x, cx.state.y), self.0.at(r.end.x, r.end.y));
        if !(from.is_finite() && to.is_finite()) {
            return Progress.score(cx, r);
        }
        let time = r.arrival.unwrap_or(cx.horizon);
        0.5 + 0.5 * ((from - to) / (time * cx.vehicle.vx_max)).clamp(-1.0, 1.0)
    }
}
