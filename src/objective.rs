//! The objective J = sum of weight * term (paper Eq. 8): which critics, with which weights.

use serde::{Deserialize, Serialize};

use std::sync::Arc;

use crate::critics::{
    Clearance, Critic, CycleContext, Heading, Hysteresis, PaperDistance, PaperHeading, PaperVelocity, PathHeading, PathProgress, Progress,
};
use crate::world::CostToGo;
use crate::planner::PlannerParams;
use crate::rollout::Rollout;

/// Which objective the planner maximises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveKind {
    /// Ours (default): heading with arrival, signed progress, clearance over `clearance_scale`, and a
    /// small hysteresis term; removes the three failure mechanisms of design.md.
    #[default]
    Progress,
    /// Eq. 8-11 as written: heading, raw speed, clearance over `obstacle_influence`.
    Paper,
    /// `progress` with heading and progress measured along the shortest obstacle-free path to the
    /// target (a navigation function, as in global DWA) instead of the straight line.
    Navigation,
}

/// Term weights (paper Table 2; `hysteresis` is ours and only the `progress` objective uses it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Weights {
    pub heading: f64,
    pub velocity: f64,
    pub distance: f64,
    pub hysteresis: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights { heading: 1.0, velocity: 1.0, distance: 0.5, hysteresis: 0.05 }
    }
}

/// Most terms an objective may have; terms are kept in a fixed array to stay off the heap per candidate.
pub const MAX_TERMS: usize = 4;

pub struct Objective {
    terms: Vec<(Box<dyn Critic>, f64)>,
}

/// Term values of one rollout, in the objective's order, and their weighted sum.
#[derive(Clone, Copy, Debug, Default)]
pub struct Score {
    pub terms: [f64; MAX_TERMS],
    pub total: f64,
}

impl Objective {
    /// The objective of `p`. `navigation` is the cost-to-go the `navigation` objective measures
    /// along; without one that objective is `progress`.
    pub fn new(p: &PlannerParams, navigation: Option<Arc<CostToGo>>) -> Self {
        let w = &p.weights;
        let terms: Vec<(Box<dyn Critic>, f64)> = match (p.objective, navigation) {
            (ObjectiveKind::Navigation, Some(nav)) => vec![
                (Box::new(PathHeading(nav.clone())), w.heading),
                (Box::new(PathProgress(nav)), w.velocity),
                (Box::new(Clearance { scale: p.clearance_scale }), w.distance),
                (Box::new(Hysteresis), w.hysteresis),
            ],
            (kind, _) => match kind {
            ObjectiveKind::Paper => vec![
                (Box::new(PaperHeading), w.heading),
                (Box::new(PaperVelocity), w.velocity),
                (Box::new(PaperDistance { influence: p.obstacle_influence }), w.distance),
            ],
            ObjectiveKind::Progress | ObjectiveKind::Navigation => vec![
                (Box::new(Heading), w.heading),
                (Box::new(Progress), w.velocity),
                (Box::new(Clearance { scale: p.clearance_scale }), w.distance),
                (Box::new(Hysteresis), w.hysteresis),
            ],
            },
        };
        assert!(terms.len() <= MAX_TERMS);
        Objective { terms }
    }

    /// Term names in order, as they appear on the wire.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.terms.iter().map(|(c, _)| c.name())
    }

    pub fn score(&self, cx: &CycleContext, r: &Rollout) -> Score {
        let mut s = Score::default();
        for (i, (critic, weight)) in self.terms.iter().enumerate() {
            let v = critic.score(cx, r);
            s.terms[i] = v;
            s.total += weight * v;
        }
        s
    }
}
