//! The objective J = sum of weight * term (paper Eq. 8): which critics, with which weights.

use serde::{Deserialize, Serialize};

use std::sync::Arc;

use crate::critics::{
    Arrival, Clearance, Critic, CycleContext, EscapeClearance, Heading, Hysteresis, PaperDistance, PaperHeading, PaperVelocity, Progress,
};
use crate::vehicle::{Response, Vehicle};
use crate::window::Mode;
use crate::world::CostToGo;
use crate::planner::PlannerParams;
use crate::rollout::{Escape, Rollout, Straighten};
use crate::scaling;

/// Which objective the planner maximises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveKind {
    /// Straight-line guidance: heading with arrival, signed progress, clearance over
    /// `clearance_scale`, and a small hysteresis term; removes the three failure mechanisms of the
    /// literal objective but knows nothing of the obstacles between here and the target.
    Progress,
    /// Eq. 8-11 as written: heading, raw speed, clearance over `obstacle_influence`.
    Paper,
    #[default]
    /// The default: guided by the shortest obstacle-free path to the target (a navigation function,
    /// as in global DWA): the estimated time of arrival from the rollout's end along that path (which
    /// charges turning onto it, so no separate heading term), clearance discounted by what the
    /// vehicle can still escape, and hysteresis.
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
    /// The `navigation` objective's time-of-arrival term.
    pub arrival: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights { heading: 1.0, velocity: 1.0, distance: 0.5, hysteresis: 0.05, arrival: 1.0 }
    }
}

/// Refining the smallest clearance only this far (m) asks just whether a rollout touches: with the
/// refinement tolerance of 0.05 m a clear rollout still reports a positive clearance.
const CONTACT_ONLY: f64 = 0.1;

/// Most terms an objective may have; terms are kept in a fixed array to stay off the heap per candidate.
pub const MAX_TERMS: usize = 4;

pub struct Objective {
    terms: Vec<(Box<dyn Critic>, f64)>,
    /// What the terms need measured along each rollout.
    pub needs: RolloutNeeds,
    /// One term's values over a cycle's rollouts, reused.
    column: Vec<f64>,
}

/// What an objective's terms read from a rollout, so that the rollout measures that and no more.
#[derive(Clone, Copy, Debug)]
pub struct RolloutNeeds {
    /// The smallest clearance is refined up to this many metres (above it no term tells the
    /// difference); a small value asks only whether the rollout touches anything.
    pub clearance_reach: f64,
    /// The escape clearance, if a term reads it.
    pub escape: Option<Escape>,
    /// Rollouts end where they enter the goal radius (where the flight would end).
    pub stop_at_goal: bool,
    /// Each command is also tried straightening out after a hold (see `rollout::Straighten`).
    pub straighten: Option<Straighten>,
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
    pub fn new(p: &PlannerParams, vehicle: &Vehicle, navigation: Option<Arc<CostToGo>>) -> Self {
        let w = &p.weights;
        let scale = p.clearance_scale(vehicle);
        let (terms, needs): (Vec<(Box<dyn Critic>, f64)>, _) = match (p.objective, navigation) {
            (ObjectiveKind::Navigation, Some(nav)) => (
                vec![
                    (Box::new(Arrival::new(nav, Response::new(vehicle, p.dt, p.envelope), p.mode != Mode::Holonomic)), w.arrival),
                    (Box::new(EscapeClearance { scale }), w.distance),
                    (Box::new(Hysteresis), w.hysteresis),
                ],
                RolloutNeeds {
                    clearance_reach: CONTACT_ONLY,
                    escape: Some(Escape { acceleration: scaling::escape_acceleration(vehicle), after: p.dt + scaling::escape_lag(vehicle), reach: scale }),
                    stop_at_goal: true,
                    straighten: Some(Straighten {
                        after: ((scaling::straighten_after(vehicle) / p.dt).round() as usize).max(1),
                        keep_lateral: p.mode == Mode::Holonomic,
                    }),
                },
            ),
            (ObjectiveKind::Paper, _) => (
                vec![
                    (Box::new(PaperHeading), w.heading),
                    (Box::new(PaperVelocity), w.velocity),
                    (Box::new(PaperDistance { influence: p.obstacle_influence }), w.distance),
                ],
                RolloutNeeds { clearance_reach: p.obstacle_influence, escape: None, stop_at_goal: false, straighten: None },
            ),
            (ObjectiveKind::Progress | ObjectiveKind::Navigation, _) => (
                vec![
                    (Box::new(Heading), w.heading),
                    (Box::new(Progress), w.velocity),
                    (Box::new(Clearance { scale }), w.distance),
                    (Box::new(Hysteresis), w.hysteresis),
                ],
                RolloutNeeds { clearance_reach: scale, escape: None, stop_at_goal: true, straighten: None },
            ),
        };
        assert!(terms.len() <= MAX_TERMS);
        Objective { terms, needs, column: Vec::new() }
    }

    /// Term names in order, as they appear on the wire.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.terms.iter().map(|(c, _)| c.name())
    }

    /// Let every term prepare for a new cycle.
    pub fn prepare(&mut self, cx: &CycleContext) {
        for (critic, _) in &mut self.terms {
            critic.prepare(cx);
        }
    }

    /// Score every rollout of a cycle: each term over all of them (so that a term may place its
    /// values relative to the cycle's best, see `Critic::normalise`), then the weighted sums.
    pub fn score_all(&mut self, cx: &CycleContext, rollouts: &mut [(Rollout, Score)], eligible: &[bool]) {
        for (_, s) in rollouts.iter_mut() {
            *s = Score::default();
        }
        for (i, (critic, weight)) in self.terms.iter().enumerate() {
            self.column.clear();
            self.column.extend(rollouts.iter().map(|(r, _)| critic.score(cx, r)));
            critic.normalise(&mut self.column, eligible);
            for ((_, s), &v) in rollouts.iter_mut().zip(&self.column) {
                s.terms[i] = v;
                s.total += weight * v;
            }
        }
    }
}
