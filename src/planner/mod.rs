//! One planning cycle of the hybrid DWA: candidates of the mode's search space, rollouts of those
//! the search reaches (`search`: coarse to fine, or every one), the objective, and the
//! admissibility (braking) check in score order.
//!
//! Safety: a candidate is admissible when its first control period keeps the footprint clear and,
//! from the end of that period, the vehicle can still brake to rest by one of its fallbacks without
//! contact. A contact later in the rollout only cuts the rollout short (it is scored by where it got
//! to; the progress and paper objectives, which have no escape clearance, drop such a candidate
//! unless it is a fallback). The fallbacks are always candidates, and after an admissible choice the
//! fallback that made it so is admissible at the next cycle (its path is the tail of the braking
//! path just checked), so a flight that starts safe never touches an obstacle.

pub mod critics;
pub mod fan;
pub mod fixed_point;
pub mod objective;
pub mod rollout;
pub mod scaling;
pub mod search;
pub mod side_step;
pub mod window;

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};

use crate::critics::CycleContext;
use crate::envelope::EnvelopeReading;
use crate::fan::Fan;
use crate::objective::{Objective, ObjectiveKind, Score, Weights};
use crate::rollout::{Goal, Rollout, RolloutSetup};
use crate::vehicle::{Command, Pose, Response, State, Vehicle, Velocity};
use crate::world::{ClearanceField, Traffic};
use search::{Refinement, Search};
use window::{Mode, Resolution, WindowReading};

/// Planner settings. Missing fields take the paper's Table 2; the ones in m or m/s that are left out
/// follow the vehicle (`scaling`), which gives Table 2 exactly for the paper's vehicle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    pub mode: Mode,
    /// Grid step of vx and vy, m/s (default: `scaling::speed_resolution`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_resolution: Option<f64>,
    /// Grid step of omega, rad/s (default: `scaling::turn_rate_resolution`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_rate_resolution: Option<f64>,
    pub weights: Weights,
    /// Prediction horizon ΔT, s.
    pub horizon: f64,
    /// Sampling time Δt: the rollout step and the control period, s.
    pub dt: f64,
    /// R_max of Eq. 11, m: the `paper` objective's clearance scale.
    pub obstacle_influence: f64,
    /// Clearance scale of the `progress` and `navigation` objectives, m: about a corridor's usable
    /// half-width (default: `scaling::clearance_scale`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clearance_scale: Option<f64>,
    pub objective: ObjectiveKind,
    pub window: WindowReading,
    pub envelope: EnvelopeReading,
    /// How the candidate grid is searched (`search`): coarse to fine, or every candidate.
    pub search: Search,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            mode: Mode::Hybrid,
            speed_resolution: None,
            turn_rate_resolution: None,
            weights: Weights::default(),
            horizon: 5.0,
            dt: 0.2,
            obstacle_influence: 30.0,
            clearance_scale: None,
            objective: ObjectiveKind::Navigation,
            window: WindowReading::Horizon,
            envelope: EnvelopeReading::Coordinated,
            search: Search::CoarseToFine,
        }
    }
}

impl PlannerParams {
    pub fn rollout_steps(&self) -> usize {
        (self.horizon / self.dt).round().max(1.0) as usize
    }
    /// Seconds of acceleration the dynamic window allows (Eq. 6): the horizon, or one period.
    pub fn window_time(&self) -> f64 {
        match self.window {
            WindowReading::Horizon => self.horizon,
            WindowReading::ControlPeriod => self.dt,
        }
    }
    pub fn speed_resolution(&self, v: &Vehicle) -> f64 {
        self.speed_resolution.unwrap_or_else(|| scaling::speed_resolution(v))
    }
    pub fn turn_rate_resolution(&self, v: &Vehicle) -> f64 {
        self.turn_rate_resolution.unwrap_or_else(|| scaling::turn_rate_resolution(v))
    }
    pub fn clearance_scale(&self, v: &Vehicle) -> f64 {
        self.clearance_scale.unwrap_or_else(|| scaling::clearance_scale(v))
    }
    pub fn resolution(&self, v: &Vehicle) -> Resolution {
        Resolution { speed: self.speed_resolution(v), turn_rate: self.turn_rate_resolution(v) }
    }
    /// The farthest clearance (m) any term of the objective looks at.
    pub fn clearance_horizon(&self, v: &Vehicle) -> f64 {
        (crate::objective::composition(self.objective).needs)(self, v).clearance_horizon()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    Ok,
    /// Nothing was admissible (only possible from an unsafe state): the command is the candidate
    /// that keeps clear longest (`last_resort`).
    NoAdmissibleCommand,
    /// No way to rest keeps off the moving obstacles' predicted paths for the refuge: the command
    /// flees them, the candidate that keeps clear of everything longest among those that can still
    /// come to rest clear of every still obstacle (`evade`).
    Evading,
}

/// One candidate as the evaluation map shows it.
#[derive(Clone, Copy, Debug)]
pub struct Evaluated {
    pub command: Command,
    pub admissible: bool,
    /// Its rollout straightens out after the hold (`rollout::Straighten`).
    pub straightened: bool,
    pub score: Score,
}

/// The result of one planning cycle.
#[derive(Clone, Debug)]
pub struct Plan {
    pub command: Command,
    pub status: PlanStatus,
    pub score: Score,
    /// The chosen rollout, one state per step.
    pub predicted: Vec<(f64, State)>,
    pub evaluated: usize,
    pub admissible: usize,
    /// Every candidate, admissible or not, when asked for.
    pub evaluation: Option<Vec<Evaluated>>,
    /// Positions (m) at each control period from the cycle's state, through the chosen command's
    /// first period, then to rest by the fallback that made it admissible: what a fleet's other
    /// vehicles plan around (`fleet`, `server::intents`).
    pub intent: Vec<(f64, f64)>,
}

/// A planner for one vehicle and one set of settings; reusable across cycles and maps.
pub struct Planner {
    pub params: PlannerParams,
    pub response: Response,
    pub objective: Objective,
    candidates: Vec<Command>,
    rollouts: Vec<(Rollout, Score)>,
    order: Vec<usize>,
    /// Per rollout: clear, so the planner may choose it (what relative terms measure against).
    eligible: Vec<bool>,
    scratch: Vec<crate::rollout::Sample>,
    fan: Fan,
    fallbacks: Vec<Command>,
    /// Where the objective finds its cost-to-go toward a new target (`aim`).
    guide: Option<Guide>,
}

/// The cost-to-go toward a target, for the objectives that measure along one (`None` for the
/// others): the map's navigation function, built on first use.
pub type Guide = std::sync::Arc<dyn Fn(&Goal) -> Option<std::sync::Arc<crate::world::CostToGo>> + Send + Sync>;

/// Deterministic order of candidates: deferred ones last (`side_step`, `fixed_point`), then higher total first; on
/// an exact tie, less lateral speed, then less turn rate, then more forward speed, then the lower vy
/// and omega.
fn rank(a: &(Rollout, Score), b: &(Rollout, Score)) -> Ordering {
    let (ca, cb) = (&a.0.command, &b.0.command);
    a.1.deferred
        .cmp(&b.1.deferred)
        .then(b.1.total.total_cmp(&a.1.total))
        .then(ca.vy.abs().total_cmp(&cb.vy.abs()))
        .then(ca.omega.abs().total_cmp(&cb.omega.abs()))
        .then(cb.vx.total_cmp(&ca.vx))
        .then(ca.vy.total_cmp(&cb.vy))
        .then(ca.omega.total_cmp(&cb.omega))
}

/// When (s) a rollout of `setup` meets something: infinite if it keeps clear. A rollout ends
/// before a contact (`RolloutSetup::evaluate`), so one that ends early and not in the goal met
/// something.
fn contact_time(r: &Rollout, setup: &RolloutSetup) -> f64 {
    let (dt, horizon) = (setup.response.dt, setup.steps as f64 * setup.response.dt);
    if r.min_clearance > 0.0 && (r.arrival.is_some() || r.duration > horizon - 0.5 * dt) {
        f64::INFINITY
    } else {
        r.duration
    }
}

/// Which rollout keeps clear of everything longer: the later contact (none is latest), then the
/// larger smallest clearance.
fn stays_clear(a: &Rollout, b: &Rollout, setup: &RolloutSetup) -> Ordering {
    contact_time(a, setup).total_cmp(&contact_time(b, setup)).then(a.min_clearance.total_cmp(&b.min_clearance))
}

/// The choice from an unsafe state, where no candidate can still come to rest clear (a ground
/// station's state after a gust, or a start too fast for the room ahead): of the candidates whose
/// first period is clear, the one that keeps clear longest, then the objective's best. Braking
/// straight ahead, the planner's answer before, drove a heavy vehicle into a wall it could have
/// curved away from; holding the candidate that stays clear buys the next cycle its chance. With
/// no clear first period (by the field's conservative bound: the contact may or may not come
/// within this period) the same ranking goes over every candidate, unless something moves: then
/// the answer stays the stop command (`None`), since a vehicle a moving obstacle meets should be
/// braking or at rest, not flying into it.
fn last_resort(rollouts: &[(Rollout, Score)], order: &[usize], moving: bool) -> Option<usize> {
    let any_clear = rollouts.iter().any(|r| r.0.first_clear);
    order.iter().copied().find(|&i| rollouts[i].0.first_clear || !(any_clear || moving))
}

/// The evasion, where nothing is admissible because of the moving obstacles: the braking check
/// asks a way to rest to stay off their predicted paths while the vehicle brakes and for the refuge
/// after it (`RolloutSetup::refuge`), and a vehicle at rest in something's way, or braking into
/// it, has none. Of the candidates (in `order`: clear first period, then keeping clear of
/// everything longest) the first whose first period keeps clear of the still obstacles and that
/// can still come to rest clear of them (the braking check with the moving obstacles left out and a
/// fleet's announced paths kept in). So the still obstacles' induction holds through an evasion: the
/// chosen command's way to rest is again a candidate next cycle, and it passes this same test.
///
/// Among rollouts that keep clear equally long, one that ends where no moving obstacle comes
/// within the refuge after comes first: by the horizon alone, fleeing down a moving obstacle's
/// track (it gains on the vehicle, but not within 5 s) tied with leaving the track, and vehicles
/// fled ahead of what chased them.
fn evade(
    setup: &RolloutSetup,
    start: &Pose,
    start_lb: f64,
    rollouts: &[(Rollout, Score)],
    order: &[usize],
) -> Option<usize> {
    let cooperative = Traffic { movers: Vec::new(), announced: setup.traffic.announced.clone() };
    let still = RolloutSetup { traffic: &cooperative, traffic_speed: cooperative.top_speed(), ..*setup };
    let enough = setup.response.vehicle.keep_out() + 1e-6;
    let mut order = order.to_vec();
    // A stable sort: within each class, `order`'s ranking stands.
    let class = |i: usize| {
        let r = &rollouts[i].0;
        (r.first_clear, contact_time(r, setup), setup.sheltered((r.end.x, r.end.y), setup.t0 + r.duration, enough))
    };
    let classes: Vec<(bool, f64, bool)> = (0..rollouts.len()).map(class).collect();
    order.sort_by(|&a, &b| {
        let (ca, cb) = (classes[a], classes[b]);
        cb.0.cmp(&ca.0).then(cb.1.total_cmp(&ca.1)).then(cb.2.cmp(&ca.2))
    });
    order
        .into_iter()
        .find(|&i| still.first_period_clear(start, start_lb, &rollouts[i].0) && still.can_stop(&rollouts[i].0.first))
}

/// Can rollout `i` still come to rest (the braking check after its first period)? Asked at most
/// once per rollout in a cycle: `memo` keeps the answers, since the search's rounds and the choice
/// both ask it of the best candidates.
fn can_stop_at(memo: &mut [Option<bool>], setup: &RolloutSetup, rollouts: &[(Rollout, Score)], i: usize) -> bool {
    *memo[i].get_or_insert_with(|| setup.can_stop(&rollouts[i].0.first))
}

/// Roll out `commands` and append them to the cycle's rollouts with their eligibility: each held
/// for the horizon, then (where the objective asks for it) each straightening out after its
/// hold, each pass in the candidates' order so that the fan's (vx, vy) tables are shared.
#[allow(clippy::too_many_arguments)]
fn roll_out(
    setup: &RolloutSetup,
    fan: &mut Fan,
    scratch: &mut Vec<crate::rollout::Sample>,
    out: &mut Vec<(Rollout, Score)>,
    eligible: &mut Vec<bool>,
    start: &Pose,
    start_lb: f64,
    commands: &[Command],
) {
    // The state-space model couples lateral speed and turn rate: no tables to share, each
    // candidate steps the whole model (docs/vehicle.md, "The state-space model").
    let coupled = setup.response.coupled();
    let from = out.len();
    for c in commands {
        let r = if coupled {
            setup.run_tailed(start, start_lb, c, None, scratch, |_| {})
        } else {
            let poses = fan.poses(setup.response, start, c, None);
            setup.evaluate(start, start_lb, c, scratch, |_| {}, poses)
        };
        out.push((r, Score::default()));
    }
    for c in commands {
        let Some(tail) = setup.tail(c).filter(|(_, t)| t != c) else { continue };
        let mut r = if coupled {
            setup.run_tailed(start, start_lb, c, Some(tail), scratch, |_| {})
        } else {
            let poses = fan.poses(setup.response, start, c, Some(tail));
            setup.evaluate(start, start_lb, c, scratch, |_| {}, poses)
        };
        r.straightened = true;
        out.push((r, Score::default()));
    }
    // Safety needs the first period clear and a way to rest after it (checked by the caller); a
    // command that touches later in its rollout is dropped too, except a fallback, whose rollout
    // is its own braking path and was proven clear by the braking check of the cycle before.
    let fallbacks = setup.fallbacks;
    eligible.extend(
        out[from..].iter().map(|(r, _)| r.first_clear && (r.min_clearance > 0.0 || fallbacks.contains(&r.command))),
    );
}

impl Planner {
    pub fn new(vehicle: &Vehicle, params: &PlannerParams) -> Self {
        Self::with_navigation(vehicle, params, None)
    }

    /// A planner whose `navigation` objective measures along `navigation`.
    pub fn with_navigation(
        vehicle: &Vehicle,
        params: &PlannerParams,
        navigation: Option<std::sync::Arc<crate::world::CostToGo>>,
    ) -> Self {
        Planner {
            params: params.clone(),
            response: Response::new(vehicle, params.dt, params.envelope),
            objective: Objective::new(params, vehicle, navigation),
            fallbacks: window::fallbacks(params.mode, vehicle),
            candidates: Vec::new(),
            rollouts: Vec::new(),
            order: Vec::new(),
            eligible: Vec::new(),
            scratch: Vec::new(),
            fan: Fan::default(),
            guide: None,
        }
    }

    /// The same planner, aimed anew by `guide` when its target changes.
    pub fn guided(self, guide: Guide) -> Self {
        Planner { guide: Some(guide), ..self }
    }

    /// Aims the objective at `goal` (a route's next waypoint): its cost-to-go from the guide. A
    /// planner without a guide measures toward whatever goal each plan is given.
    pub fn aim(&mut self, goal: &Goal) {
        if let Some(guide) = &self.guide {
            let beyond = goal.then.and_then(|t| guide(&Goal { position: t.next, radius: t.radius, then: None }));
            self.objective = Objective::along(&self.params, &self.response.vehicle, guide(goal), beyond);
        }
    }

    pub fn vehicle(&self) -> &Vehicle {
        &self.response.vehicle
    }

    /// Plan one cycle from `state` toward `goal` on `field`, with no moving obstacles. `evaluation`
    /// asks for every candidate.
    pub fn plan(&mut self, state: &State, goal: &Goal, field: &ClearanceField, evaluation: bool) -> Plan {
        self.plan_among(state, goal, field, &Traffic::default(), 0.0, evaluation)
    }

    /// [`plan`](Self::plan) among moving obstacles: `state` is the vehicle at time `t` (s) on the
    /// traffic's clock, and every rollout and braking path meets each obstacle where it will be.
    pub fn plan_among(
        &mut self,
        state: &State,
        goal: &Goal,
        field: &ClearanceField,
        traffic: &Traffic,
        t: f64,
        evaluation: bool,
    ) -> Plan {
        self.plan_from(&self.response.pose(state), goal, field, traffic, t, evaluation)
    }

    /// [`plan_among`](Self::plan_among) from a pose: the simulator's, whose attitude (the
    /// state-space model's hidden states) the wire does not carry.
    pub fn plan_from(
        &mut self,
        start: &Pose,
        goal: &Goal,
        field: &ClearanceField,
        traffic: &Traffic,
        t: f64,
        evaluation: bool,
    ) -> Plan {
        let (start, state) = (*start, &start.state);
        let p = &self.params;
        let vehicle = &self.response.vehicle;
        let window_time = p.window_time();
        window::candidates(
            p.mode,
            &self.response,
            &state.velocity,
            p.resolution(vehicle),
            window_time,
            &mut self.candidates,
        );

        let setup = RolloutSetup {
            response: &self.response,
            field,
            goal,
            steps: p.rollout_steps(),
            enough: self.objective.needs.clearance_reach,
            stop_at_goal: self.objective.needs.stop_at_goal,
            escape: self.objective.needs.escape,
            fallbacks: &self.fallbacks,
            traffic,
            traffic_speed: traffic.top_speed(),
            t0: t,
            straighten: self.objective.needs.straighten,
            // A rest point must stay clear of what moves for as long as the planner looks ahead:
            // where one is predicted to cross it, the vehicle would have to flee from rest (docs/planner.md,
            // "Moving obstacles").
            refuge: p.horizon,
        };
        let cx = CycleContext {
            state,
            goal,
            vehicle: &self.response.vehicle,
            horizon: p.horizon,
            distance_to_goal: goal.distance(state.x, state.y),
        };
        self.objective.prepare(&cx);
        let start_lb = setup.clearance(state);
        self.rollouts.clear();
        self.rollouts.reserve(2 * self.candidates.len());
        self.fan.reset(setup.steps);
        self.eligible.clear();
        let mut refinement = Refinement::split(p.search, &mut self.candidates, p.resolution(vehicle), &self.fallbacks);
        let mut batch = std::mem::take(&mut self.candidates);
        roll_out(
            &setup,
            &mut self.fan,
            &mut self.scratch,
            &mut self.rollouts,
            &mut self.eligible,
            &start,
            start_lb,
            &batch,
        );
        self.objective.score_all(&cx, &mut self.rollouts, &self.eligible);
        // Where nothing moves, holding still at rest short of the target is a fixed point
        // (`fixed_point`); at the target it is the point. Marked after every scoring round: each
        // round rewrites the scores (and `side_step::defer` sets every mark), and the seeds of the
        // next round are ranked on them.
        let still = traffic.is_empty() && cx.distance_to_goal > goal.radius;
        if still {
            fixed_point::defer(vehicle, &state.velocity, &mut self.rollouts);
        }
        let mut admissible: Vec<Option<bool>> = vec![None; self.rollouts.len()];
        for _ in 0..search::ROUNDS {
            if refinement.remaining() == 0 {
                break;
            }
            self.order.clear();
            self.order.extend((0..self.rollouts.len()).filter(|&i| self.eligible[i]));
            let rollouts = &self.rollouts;
            // The seeds are nearly always among the best few: rank those, and the rest only if
            // they run out (a sort of every rollout each round cost 3 % of the cycle).
            let head = (8 * search::SEEDS).min(self.order.len());
            if head < self.order.len() {
                self.order.select_nth_unstable_by(head, |&a, &b| rank(&rollouts[a], &rollouts[b]));
            }
            self.order[..head].sort_unstable_by(|&a, &b| rank(&rollouts[a], &rollouts[b]));
            let mut seeds: Vec<Command> = Vec::with_capacity(search::SEEDS);
            for k in 0..self.order.len() {
                if seeds.len() == search::SEEDS {
                    break;
                }
                if k == head {
                    self.order[head..].sort_unstable_by(|&a, &b| rank(&rollouts[a], &rollouts[b]));
                }
                let i = self.order[k];
                let c = rollouts[i].0.command;
                if seeds.contains(&c) {
                    continue;
                }
                if can_stop_at(&mut admissible, &setup, rollouts, i) {
                    seeds.push(c);
                }
            }
            batch.clear();
            for c in &seeds {
                refinement.around(c, &mut batch);
            }
            if batch.is_empty() {
                break;
            }
            roll_out(
                &setup,
                &mut self.fan,
                &mut self.scratch,
                &mut self.rollouts,
                &mut self.eligible,
                &start,
                start_lb,
                &batch,
            );
            self.objective.score_more(&cx, &mut self.rollouts, &self.eligible);
            if still {
                fixed_point::defer(vehicle, &state.velocity, &mut self.rollouts);
            }
            admissible.resize(self.rollouts.len(), None);
        }
        self.candidates = batch;
        let rollouts = &self.rollouts;
        self.order.clear();
        self.order.extend((0..rollouts.len()).filter(|&i| self.eligible[i]));
        let clear_count = self.order.len();
        // Admissibility in score order: the first candidate that can still stop is the choice. Most
        // cycles the best one can, so try it before paying for a sort.
        let mut can_stop = |i: usize| can_stop_at(&mut admissible, &setup, rollouts, i);
        let mut chosen = None;
        if !evaluation {
            let best = self.order.iter().copied().min_by(|&a, &b| rank(&rollouts[a], &rollouts[b]));
            if let Some(i) = best.filter(|&i| can_stop(i)) {
                chosen = Some(i);
            }
        }
        if chosen.is_none() {
            self.order.sort_unstable_by(|&a, &b| rank(&rollouts[a], &rollouts[b]));
            for &i in &self.order {
                if can_stop(i) && chosen.is_none() {
                    chosen = Some(i);
                    if !evaluation {
                        break;
                    }
                }
            }
        }
        let admissible: Vec<bool> = admissible.iter().map(|a| a == &Some(true)).collect();
        let admissible_count = if evaluation { admissible.iter().filter(|a| **a).count() } else { clear_count };

        let mut status = PlanStatus::Ok;
        if chosen.is_none() {
            // Clear first periods first, then what keeps clear longest, then the objective.
            let mut order: Vec<usize> = (0..rollouts.len()).collect();
            order.sort_by(|&a, &b| {
                let (ra, rb) = (&rollouts[a].0, &rollouts[b].0);
                rb.first_clear
                    .cmp(&ra.first_clear)
                    .then(stays_clear(rb, ra, &setup))
                    .then_with(|| rank(&rollouts[a], &rollouts[b]))
            });
            let evasion =
                if traffic.movers.is_empty() { None } else { evade(&setup, &start, start_lb, rollouts, &order) };
            (chosen, status) = match evasion {
                Some(e) => (Some(e), PlanStatus::Evading),
                None => (last_resort(rollouts, &order, !traffic.is_empty()), PlanStatus::NoAdmissibleCommand),
            };
        }
        let straightened = chosen.is_some_and(|i| rollouts[i].0.straightened);
        let (command, score) = match chosen {
            Some(i) => (rollouts[i].0.command, rollouts[i].1),
            None => {
                let stop = rollouts.iter().find(|r| r.0.command == Velocity::ZERO).map(|r| r.1).unwrap_or_default();
                (Velocity::ZERO, stop)
            }
        };
        let mut predicted = Vec::with_capacity(setup.steps);
        let mut k = 0;
        let tail = if straightened { setup.tail(&command) } else { None };
        setup.run_tailed(&start, start_lb, &command, tail, &mut self.scratch, |s| {
            k += 1;
            predicted.push((k as f64 * p.dt, *s));
        });
        let evaluation = evaluation.then(|| {
            rollouts
                .iter()
                .zip(&admissible)
                .map(|((r, s), &a)| Evaluated {
                    command: r.command,
                    admissible: a,
                    straightened: r.straightened,
                    score: *s,
                })
                .collect()
        });
        let mut intent = vec![(state.x, state.y)];
        intent.extend(setup.braking_path(&self.response.step(&start, &command)));
        Plan {
            command,
            status,
            score,
            predicted,
            evaluated: rollouts.len(),
            admissible: admissible_count,
            evaluation,
            intent,
        }
    }
}
