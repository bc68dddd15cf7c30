//! The objective J = sum of weight * term (paper Eq. 8): which critics, with which weights.
//!
//! [`COMPOSITIONS`] is the registry: every objective kind's terms, each with its wire name (its key
//! in `weights` and in `score` and `evaluation` entries), its default weight and how to build its
//! critic, and what the terms need measured along a rollout. Validation, the spec's weights map, the
//! `GET /v1/objectives` reply and the page's weight fields all read it, so a new term is a file in
//! `critics/` and one `Term` here (docs/critics.md).

use serde::{Deserialize, Serialize};

use std::sync::Arc;

use crate::critics::{
    Arrival, Clearance, Critic, CycleContext, EscapeClearance, Heading, Hysteresis, PaperDistance, PaperHeading,
    PaperVelocity, Progress,
};
use crate::planner::PlannerParams;
use crate::rollout::{Escape, Rollout, Straighten};
use crate::scaling;
use crate::vehicle::{Response, Vehicle};
use crate::window::Mode;
use crate::world::CostToGo;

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

/// What a critic is built from: the request's settings and vehicle, and the map's cost-to-go to the
/// target for a composition that measures along it.
pub struct Build<'a> {
    pub params: &'a PlannerParams,
    pub vehicle: &'a Vehicle,
    pub navigation: Option<&'a Arc<CostToGo>>,
    /// Toward the route's next waypoint, when the target is one flown through.
    pub beyond: Option<&'a Arc<CostToGo>>,
}

impl Build<'_> {
    fn clearance_scale(&self) -> f64 {
        self.params.clearance_scale(self.vehicle)
    }
}

/// One term of an objective.
pub struct Term {
    /// The name on the wire: the key of its weight and of its value in `score` and `evaluation`.
    /// Critics that do the same job in different objectives share a name, and so a weight.
    pub name: &'static str,
    /// Its weight when the request gives none (paper Table 2 for the paper's terms).
    pub weight: f64,
    pub build: fn(&Build) -> Box<dyn Critic>,
}

/// One objective kind: its terms and what they read from a rollout.
pub struct Composition {
    pub kind: ObjectiveKind,
    pub terms: &'static [Term],
    /// A term measures along the map's cost-to-go (`Build::navigation`), so the map must build one;
    /// without it the planner flies `progress` instead.
    pub navigation: bool,
    pub needs: fn(&PlannerParams, &Vehicle) -> RolloutNeeds,
    /// The planner setting that bounds how far the terms look at clearance (what
    /// `RolloutNeeds::clearance_horizon` follows), named as a request names it.
    pub clearance_setting: &'static str,
}

/// Refining the smallest clearance only this far (m) asks just whether a rollout touches: with the
/// refinement tolerance of 0.05 m a clear rollout still reports a positive clearance.
const CONTACT_ONLY: f64 = 0.1;

/// The registry. A request's weight for a name serves every objective that has a term of that
/// name; a term the request leaves out takes its own default here.
pub const COMPOSITIONS: &[Composition] = &[
    Composition {
        kind: ObjectiveKind::Paper,
        terms: &[
            Term { name: "heading", weight: 1.0, build: |_| Box::new(PaperHeading) },
            Term { name: "velocity", weight: 1.0, build: |_| Box::new(PaperVelocity) },
            Term {
                name: "distance",
                weight: 0.5,
                build: |b| Box::new(PaperDistance { influence: b.params.obstacle_influence }),
            },
        ],
        navigation: false,
        needs: |p, _| RolloutNeeds {
            clearance_reach: p.obstacle_influence,
            escape: None,
            stop_at_goal: false,
            straighten: None,
        },
        clearance_setting: "obstacle_influence",
    },
    Composition {
        kind: ObjectiveKind::Progress,
        terms: &[
            Term { name: "heading", weight: 1.0, build: |_| Box::new(Heading) },
            Term { name: "velocity", weight: 1.0, build: |_| Box::new(Progress) },
            Term { name: "distance", weight: 0.5, build: |b| Box::new(Clearance { scale: b.clearance_scale() }) },
            Term { name: "hysteresis", weight: 0.05, build: |_| Box::new(Hysteresis) },
        ],
        navigation: false,
        needs: |p, v| RolloutNeeds {
            clearance_reach: p.clearance_scale(v),
            escape: None,
            stop_at_goal: true,
            straighten: None,
        },
        clearance_setting: "clearance_scale",
    },
    Composition {
        kind: ObjectiveKind::Navigation,
        terms: &[
            Term {
                name: "arrival",
                weight: 1.0,
                build: |b| {
                    let p = b.params;
                    let navigation =
                        b.navigation.expect("the navigation objective is built with the map's cost-to-go").clone();
                    Box::new(
                        Arrival::new(
                            navigation,
                            Response::new(b.vehicle, p.dt, p.envelope),
                            p.mode != Mode::Holonomic,
                            p.horizon,
                        )
                        .with_beyond(b.beyond.cloned()),
                    )
                },
            },
            // Twice the paper's weight: with `turn_loss` pricing turns at what they cost, 0.5 let
            // every mode trade its comfort for time (suite seed 91, median smallest clearance of
            // the hybrid 0.59 m, non-holonomic 0.18 m); at 1.0 they keep 1.06 and 0.77 m and the
            // hybrid is still 10 % faster than before the turn model (docs/decisions.md, "Turns priced").
            Term {
                name: "distance",
                weight: 1.0,
                build: |b| Box::new(EscapeClearance::new(b.clearance_scale(), b.navigation.cloned())),
            },
            Term { name: "hysteresis", weight: 0.05, build: |_| Box::new(Hysteresis) },
            #[cfg(test)]
            Term { name: "probe", weight: 0.0, build: |_| Box::new(crate::critics::Probe) },
        ],
        navigation: true,
        needs: |p, v| RolloutNeeds {
            clearance_reach: CONTACT_ONLY,
            escape: Some(Escape {
                acceleration: scaling::escape_acceleration(v),
                after: p.dt + scaling::escape_lag(v),
                reach: p.clearance_scale(v),
            }),
            stop_at_goal: true,
            straighten: Some(Straighten {
                after: ((scaling::straighten_after(v) / p.dt).round() as usize).max(1),
                keep_lateral: p.mode == Mode::Holonomic,
            }),
        },
        clearance_setting: "clearance_scale",
    },
];

/// The registered composition of `kind`.
pub fn composition(kind: ObjectiveKind) -> &'static Composition {
    COMPOSITIONS.iter().find(|c| c.kind == kind).expect("every objective kind is registered")
}

/// The first term of each name, in registry order: the names a request may weight. Its weight is
/// that first objective's default only; a name's default may differ between objectives.
pub fn weight_terms() -> impl Iterator<Item = &'static Term> {
    let all = || COMPOSITIONS.iter().flat_map(|c| c.terms);
    all().enumerate().filter(move |&(i, t)| !all().take(i).any(|u| u.name == t.name)).map(|(_, t)| t)
}

/// Most terms an objective has: the length of a score's fixed array, which keeps scores off the
/// heap per candidate.
pub const MAX_TERMS: usize = {
    let (mut i, mut most) = (0, 0);
    while i < COMPOSITIONS.len() {
        if COMPOSITIONS[i].terms.len() > most {
            most = COMPOSITIONS[i].terms.len();
        }
        i += 1;
    }
    most
};

/// The term weights a request gives, by term name; a term it leaves out keeps its own default
/// (`Term::weight`), which may differ between objectives (the clearance terms: see `COMPOSITIONS`).
/// A name no term has is refused when read, naming the field (`planner.weights.foo`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Weights(Vec<(&'static str, f64)>);

impl Weights {
    /// The weight the request gives the term `name`, if it gives one.
    pub fn given(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| *n == name).map(|&(_, w)| w)
    }
    /// The weight of `term`: the request's, or else the term's default.
    pub fn of(&self, term: &Term) -> f64 {
        self.given(term.name).unwrap_or(term.weight)
    }
    /// The weights the request gives.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.0.iter().copied()
    }
}

impl Serialize for Weights {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.iter())
    }
}

/// A registered term name, read as a map key so that a wrong one is refused at its own path.
struct WeightName(&'static str);

impl<'de> Deserialize<'de> for WeightName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = WeightName;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a term name")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<WeightName, E> {
                match weight_terms().find(|t| t.name == v) {
                    Some(t) => Ok(WeightName(t.name)),
                    None => {
                        let known: Vec<String> = weight_terms().map(|t| format!("`{}`", t.name)).collect();
                        Err(E::custom(format_args!("unknown term `{v}`, expected one of {}", known.join(", "))))
                    }
                }
            }
        }
        d.deserialize_str(Visitor)
    }
}

impl<'de> Deserialize<'de> for Weights {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Weights;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map of term names to weights")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Weights, A::Error> {
                let mut weights = Weights::default();
                while let Some(WeightName(name)) = map.next_key()? {
                    if weights.given(name).is_some() {
                        return Err(serde::de::Error::duplicate_field(name));
                    }
                    let w: f64 = map.next_value()?;
                    weights.0.push((name, w));
                }
                Ok(weights)
            }
        }
        d.deserialize_map(Visitor)
    }
}

pub struct Objective {
    terms: Vec<Weighted>,
    /// What the terms need measured along each rollout.
    pub needs: RolloutNeeds,
    /// Each scored rollout's term values before `Critic::normalise`, kept so that rollouts added
    /// later in the cycle (the coarse-to-fine search) are scored once and the rest renormalised.
    raw: Vec<[f64; MAX_TERMS]>,
    /// One term's values over a cycle's rollouts, reused.
    column: Vec<f64>,
    /// The arrival term's index, where the hybrid defers side-steps against it (`side_step`).
    side_steps: Option<usize>,
}

/// A built term with its name and weight.
struct Weighted {
    name: &'static str,
    critic: Box<dyn Critic>,
    weight: f64,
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

impl RolloutNeeds {
    /// The farthest clearance (m) any term looks at: how far the map's clearance field must reach.
    /// With an escape clearance that is its reach (the smallest clearance then only asks whether the
    /// rollout touches).
    pub fn clearance_horizon(&self) -> f64 {
        self.escape.map_or(self.clearance_reach, |e| e.reach)
    }
}

/// Term values of one rollout, in the objective's order, and their weighted sum.
#[derive(Clone, Copy, Debug, Default)]
pub struct Score {
    pub terms: [f64; MAX_TERMS],
    pub total: f64,
    /// Ranked behind every candidate that is not, whatever its total: a side-step the hybrid may
    /// not begin (`side_step`), or the hold at rest where nothing moves (`fixed_point`).
    pub deferred: bool,
}

impl Objective {
    /// The objective of `p`. `navigation` is the cost-to-go the `navigation` objective measures
    /// along; without one that objective is `progress`.
    pub fn new(p: &PlannerParams, vehicle: &Vehicle, navigation: Option<Arc<CostToGo>>) -> Self {
        Objective::along(p, vehicle, navigation, None)
    }

    /// [`new`](Self::new) for a target flown through: `beyond` is the cost-to-go toward the
    /// route's next waypoint.
    pub fn along(
        p: &PlannerParams,
        vehicle: &Vehicle,
        navigation: Option<Arc<CostToGo>>,
        beyond: Option<Arc<CostToGo>>,
    ) -> Self {
        let mut c = composition(p.objective);
        if c.navigation && navigation.is_none() {
            c = composition(ObjectiveKind::Progress);
        }
        let build = Build { params: p, vehicle, navigation: navigation.as_ref(), beyond: beyond.as_ref() };
        let terms: Vec<Weighted> = c
            .terms
            .iter()
            .map(|t| Weighted { name: t.name, critic: (t.build)(&build), weight: p.weights.of(t) })
            .collect();
        let side_steps = if p.mode == Mode::Hybrid { terms.iter().position(|t| t.name == "arrival") } else { None };
        Objective { terms, needs: (c.needs)(p, vehicle), raw: Vec::new(), column: Vec::new(), side_steps }
    }

    /// Term names in order, as they appear on the wire.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.terms.iter().map(|t| t.name)
    }

    /// Let every term prepare for a new cycle.
    pub fn prepare(&mut self, cx: &CycleContext) {
        for t in &mut self.terms {
            t.critic.prepare(cx);
        }
    }

    /// Score every rollout of a cycle: each term over all of them (so that a term may place its
    /// values relative to the cycle's best, see `Critic::normalise`), then the weighted sums.
    pub fn score_all(&mut self, cx: &CycleContext, rollouts: &mut [(Rollout, Score)], eligible: &[bool]) {
        self.raw.clear();
        self.score_more(cx, rollouts, eligible);
    }

    /// [`score_all`](Self::score_all) where the rollouts scored before (this cycle) are the first
    /// of `rollouts`, unchanged: only the new ones are scored, and all are placed anew.
    pub fn score_more(&mut self, cx: &CycleContext, rollouts: &mut [(Rollout, Score)], eligible: &[bool]) {
        let done = self.raw.len();
        for (r, _) in &rollouts[done..] {
            let mut values = [0.0; MAX_TERMS];
            for (v, t) in values.iter_mut().zip(&self.terms) {
                *v = t.critic.score(cx, r);
            }
            self.raw.push(values);
        }
        for (_, s) in rollouts.iter_mut() {
            *s = Score::default();
        }
        for (i, t) in self.terms.iter().enumerate() {
            self.column.clear();
            self.column.extend(self.raw.iter().map(|v| v[i]));
            t.critic.normalise(&mut self.column, eligible);
            for ((_, s), &v) in rollouts.iter_mut().zip(&self.column) {
                s.terms[i] = v;
                s.total += t.weight * v;
            }
        }
        if let Some(arrival) = self.side_steps {
            crate::side_step::defer(cx, rollouts, eligible, arrival);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_given_weight_serves_every_objective_and_the_rest_keep_their_own() {
        let term = |kind, name| composition(kind).terms.iter().find(|t| t.name == name).unwrap();
        let (paper, navigation) = (term(ObjectiveKind::Paper, "distance"), term(ObjectiveKind::Navigation, "distance"));
        // Table 2's weight for the paper's Eq. 11; the navigation objective's escape clearance its own.
        assert_eq!((paper.weight, navigation.weight), (0.5, 1.0));
        let none = Weights::default();
        assert_eq!((none.of(paper), none.of(navigation)), (0.5, 1.0));
        let given: Weights = serde_json::from_str(r#"{"distance": 0.3}"#).unwrap();
        assert_eq!((given.of(paper), given.of(navigation)), (0.3, 0.3));
    }

    #[test]
    fn every_kind_is_registered_once() {
        for kind in [ObjectiveKind::Paper, ObjectiveKind::Progress, ObjectiveKind::Navigation] {
            assert_eq!(COMPOSITIONS.iter().filter(|c| c.kind == kind).count(), 1, "{kind:?}");
        }
    }

    #[test]
    fn weights_read_as_before() {
        let w: Weights = serde_json::from_str(r#"{"heading": 2, "arrival": 0.5}"#).unwrap();
        assert_eq!((w.given("heading"), w.given("arrival"), w.given("distance")), (Some(2.0), Some(0.5), None));
        // What is written back is what was given.
        assert_eq!(serde_json::to_value(&w).unwrap(), serde_json::json!({"heading": 2.0, "arrival": 0.5}));
        assert_eq!(serde_json::to_value(Weights::default()).unwrap(), serde_json::json!({}));
        let e = serde_json::from_str::<Weights>(r#"{"foo": 1}"#).unwrap_err().to_string();
        assert!(
            e.contains(
                "unknown term `foo`, expected one of `heading`, `velocity`, `distance`, `hysteresis`, `arrival`"
            ),
            "{e}"
        );
        assert!(serde_json::from_str::<Weights>(r#"{"heading": 1, "heading": 2}"#).is_err());
    }

    /// docs/critics.md, followed: `critics::Probe` is one file and one `Term` above
    /// (both under cfg(test)), and with nothing else it is weighted, scored in every evaluation entry
    /// of a plan reply and listed by GET /v1/objectives.
    #[test]
    fn a_critic_registered_in_one_place_reaches_the_wire() {
        let listed = crate::api::objectives();
        let navigation = listed.iter().find(|o| o.objective == ObjectiveKind::Navigation).unwrap();
        assert!(navigation.terms.iter().any(|t| t.name == "probe" && t.weight == 0.0));
        // Searched exhaustively: the coarse-to-fine search follows the scores, so the probe's weight
        // would change which candidates it evaluates.
        let request = |weights: &str| {
            let body = format!(
                r#"{{"world": {{"obstacles": [{{"type": "circle", "center": [40, 0], "radius": 4}}]}}, "state": {{"position": [0, 0], "velocity": [10, 0, 0]}},
                    "goal": {{"position": [130, 0]}}, "planner": {{"weights": {weights}, "search": "exhaustive"}}, "evaluation": true}}"#
            );
            let req: crate::api::PlanRequest = crate::api::parse(body.as_bytes()).unwrap();
            serde_json::to_value(crate::api::Engine::default().plan(&req).unwrap()).unwrap()
        };
        let (plain, weighted) = (request("{}"), request(r#"{"probe": 2}"#));
        let (plain, weighted) = (plain["evaluation"].as_array().unwrap(), weighted["evaluation"].as_array().unwrap());
        assert_eq!(plain.len(), weighted.len());
        for (a, b) in plain.iter().zip(weighted) {
            let probe = a["probe"].as_f64().expect("every entry scores the probe");
            assert!((probe - a["command"][0].as_f64().unwrap() / 30.0).abs() < 1e-12, "{a}");
            assert!(
                (b["total"].as_f64().unwrap() - a["total"].as_f64().unwrap() - 2.0 * probe).abs() < 1e-9,
                "{a} {b}"
            );
        }
    }
}
