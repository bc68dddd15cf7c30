//! Properties over random seeded maps and starts, in all three modes and at both vehicle scales (the
//! suite's posts family flies a robot-sized vehicle): every command lies in its mode's search space
//! and the turn envelope; the flown footprint never touches an obstacle; the same input gives the
//! same output; the hybrid's choice is never worse than its non-holonomic subset's best; among
//! moving obstacles a flight never drives into anything (`struck` is the only contact there is); a
//! fleet never touches itself.

use hybrid_dwa::api::{Engine, ObstacleSpec, PlanRequest, SimulateReply, SimulateRequest, StateSpec};
use hybrid_dwa::envelope::{EnvelopeReading, turn_limit};
use hybrid_dwa::objective::ObjectiveKind;
use hybrid_dwa::sim::Outcome;
use hybrid_dwa::suite::{Family, generate};
use hybrid_dwa::vehicle::{ResponseModel, Vehicle, Velocity, braking_distance_bound};
use hybrid_dwa::window::Mode;
use hybrid_dwa::world::ObstacleShape;
use proptest::prelude::*;

fn family() -> impl Strategy<Value = Family> {
    prop::sample::select(Family::ALL.to_vec())
}

fn mode() -> impl Strategy<Value = Mode> {
    prop::sample::select(Mode::ALL.to_vec())
}

fn in_space(mode: Mode, v: &Vehicle, c: &Velocity) -> bool {
    let envelope = c.omega.abs() <= turn_limit(v, c.vx, EnvelopeReading::Coordinated) + 1e-12;
    let limits = c.vx >= v.vx_min && c.vx <= v.vx_max && c.vy.abs() <= v.vy_max + 1e-12;
    let shape = match mode {
        Mode::Holonomic => c.omega == 0.0 && c.vx <= v.transition_speed,
        Mode::Nonholonomic => c.vy == 0.0,
        Mode::Hybrid => c.vx <= v.transition_speed || c.vy == 0.0,
    };
    envelope && limits && shape
}

/// A generated map's flight in `mode`, 60 s at most, from a start at `speed` (of 30 m/s, in
/// proportion to the vehicle: the posts family flies a 2 m/s robot) and `heading`.
fn flight_request(family: Family, seed: u64, mode: Mode, speed: f64, heading: f64) -> SimulateRequest {
    let mut req = generate(family, seed, 0).request;
    req.planner.mode = mode;
    req.start.velocity = Velocity::new(speed * req.vehicle.vx_max / 30.0, 0.0, 0.0);
    req.start.heading = heading;
    req.max_time = 60.0;
    req
}

/// The safety property is about safe starts: ones from which the vehicle can still stop. (From an
/// unsafe one the planner says `no_admissible_command` and holds what keeps clear longest.)
fn safe_start(engine: &Engine, req: &SimulateRequest) -> bool {
    engine.plan(&req.plan_at_start()).unwrap().status == hybrid_dwa::planner::PlanStatus::Ok
}

/// Fly `req` and check what every flight from a safe start shows: no contact, and every command in
/// its mode's search space.
fn fly_clear(engine: &Engine, req: &SimulateRequest) -> Result<SimulateReply, TestCaseError> {
    let r = engine.simulate(req, None).unwrap();
    prop_assert_ne!(r.outcome, Outcome::Collided);
    prop_assert!(r.min_clearance > 0.0, "min clearance {}", r.min_clearance);
    for p in &r.trajectory {
        prop_assert!(
            in_space(req.planner.mode, &req.vehicle, &p.command),
            "{:?} outside the {} space",
            p.command,
            req.planner.mode.name()
        );
    }
    Ok(r)
}

/// `default` cases in CI; `HDWA_PROPTEST_CASES=N` runs N (a long hunt on a spare machine). A
/// failure it finds is saved by proptest as a regression seed file beside the tests (commit it) and
/// replayed first on every later run.
fn cases(default: u32) -> u32 {
    std::env::var("HDWA_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// The hybrid search space contains every non-holonomic command, so in any cycle its choice
    /// scores at least as well as the best admissible non-holonomic candidate of that same cycle
    /// that is not deferred (the one deferred non-holonomic command, the hold at rest where nothing
    /// moves, is deferred in every mode: `fixed_point`).
    #[test]
    fn the_hybrid_choice_never_scores_below_the_best_non_holonomic_candidate(family in family(), seed in 0u64..1000, t in 0.0f64..20.0) {
        let mut req = generate(family, seed, 0).request;
        req.planner.mode = Mode::Hybrid;
        req.max_time = t.max(0.2);
        let engine = Engine::default();
        // A state somewhere along the hybrid's own flight.
        let flight = engine.simulate(&req, None).unwrap();
        let at = flight.trajectory.last().unwrap();
        let plan = PlanRequest {
            origin: None,
            route: Vec::new(),
            vehicle: req.vehicle.clone(),
            planner: req.planner.clone(),
            world: req.world.clone(),
            state: StateSpec { position: at.position, heading: at.heading, velocity: at.velocity },
            goal: req.goal,
            evaluation: true,
            stamp: None,
            deadline: None,
        };
        let reply = engine.plan(&plan).unwrap();
        let total = |e: &hybrid_dwa::api::EvaluationEntry| e.score["total"];
        let best_nonholonomic = reply.evaluation.as_ref().unwrap().iter()
            .filter(|e| e.admissible && !e.deferred && in_space(Mode::Nonholonomic, &req.vehicle, &e.command))
            .map(total)
            .fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(reply.score["total"] >= best_nonholonomic, "chosen {} < non-holonomic {}", reply.score["total"], best_nonholonomic);
    }

    /// Whole flights on generated maps from random starts and speeds.
    #[test]
    fn flights_stay_clear_and_in_the_search_space(family in family(), seed in 0u64..1000, mode in mode(),
                                                   speed in 0.0f64..15.0, heading in -0.6f64..0.6,
                                                   objective in prop::sample::select(vec![ObjectiveKind::Progress, ObjectiveKind::Paper, ObjectiveKind::Navigation])) {
        let mut req = flight_request(family, seed, mode, speed, heading);
        req.planner.objective = objective;
        let engine = Engine::default();
        prop_assume!(safe_start(&engine, &req));
        let r = fly_clear(&engine, &req)?;
        for p in &r.trajectory {
            // The vehicle itself obeys the envelope and the no-lateral-speed-above-v_c rule.
            let v = p.velocity;
            prop_assert!(v.omega.abs() <= turn_limit(&req.vehicle, v.vx, EnvelopeReading::Coordinated) + 1e-12);
            prop_assert!(v.vx <= req.vehicle.transition_speed || v.vy == 0.0);
        }
        // Same input, same output (timing fields aside).
        let again = engine.simulate(&req, None).unwrap();
        prop_assert_eq!(r.outcome, again.outcome);
        prop_assert_eq!(r.trajectory.len(), again.trajectory.len());
        for (a, b) in r.trajectory.iter().zip(&again.trajectory) {
            prop_assert_eq!(a.position, b.position);
            prop_assert_eq!(a.command, b.command);
        }
    }

    /// Whole flights on generated maps with moving obstacles added across the way (speeds and sizes
    /// in proportion to the vehicle): passive safety. No contact with a static obstacle and none
    /// while driving into a moving one; a contact at rest or fleeing is `struck`, and then only.
    #[test]
    fn among_moving_obstacles_a_flight_never_drives_into_anything(family in family(), seed in 0u64..1000, mode in mode(),
            movers in prop::collection::vec((0.1f64..0.9, -1.0f64..1.0, 0.0f64..15.0, -3.2f64..3.2, 0.5f64..5.0), 1..5)) {
        let mut req = generate(family, seed, 0).request;
        req.planner.mode = mode;
        req.max_time = 60.0;
        let scale = req.vehicle.vx_max / 30.0;
        let (s, g) = (req.start.position, req.goal.position);
        let length = (g[0] - s[0]).hypot(g[1] - s[1]);
        for (along, side, speed, angle, radius) in movers {
            // A point on the way, up to half its length aside, and a velocity that may cross it.
            let (ux, uy) = ((g[0] - s[0]) / length, (g[1] - s[1]) / length);
            let (d, off) = (along * length, side * 0.5 * length);
            let center = [s[0] + d * ux - off * uy, s[1] + d * uy + off * ux];
            let v = speed * scale;
            req.world.obstacles.push(ObstacleSpec {
                shape: ObstacleShape::Circle { center, radius: radius * scale.max(0.1) },
                velocity: Some([v * angle.cos(), v * angle.sin()]),
            });
        }
        let engine = Engine::default();
        // A safe start: valid (clear of everything where it is now) and able to stop.
        let first = engine.plan(&req.plan_at_start());
        prop_assume!(first.as_ref().is_ok_and(|p| p.status != hybrid_dwa::planner::PlanStatus::NoAdmissibleCommand));
        let r = engine.simulate(&req, None).unwrap();
        prop_assert_ne!(r.outcome, Outcome::Collided);
        if r.outcome != Outcome::Struck {
            prop_assert!(r.min_clearance > 0.0, "{:?} with min clearance {}", r.outcome, r.min_clearance);
        }
        for p in &r.trajectory {
            prop_assert!(in_space(mode, &req.vehicle, &p.command), "{:?} outside the {} space", p.command, mode.name());
        }
    }

    /// Random fleets of two to four vehicles (any modes) crossing an open map with a few trees: no
    /// vehicle touches a still obstacle and no two footprints ever touch (the announced-intent rule).
    #[test]
    fn a_fleet_never_touches_itself(seed in 0u64..1000, vehicles in prop::collection::vec((mode(), -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 2..5)) {
        let map = generate(Family::Encounters, seed, 0).request;
        let still: Vec<ObstacleSpec> = map.world.obstacles.iter().filter(|o| o.velocity.is_none()).cloned().collect();
        let members: Vec<serde_json::Value> = vehicles.iter().map(|&(mode, a, b, c, d)| {
            // Starts along the south edge and goals along the north one, so that paths cross.
            serde_json::json!({"start": {"position": [10.0 * a, 80.0 * b]}, "goal": {"position": [240.0 + 10.0 * c, 80.0 * d]},
                               "planner": {"mode": mode.name()}})
        }).collect();
        let req = serde_json::json!({"world": {"obstacles": still, "bounds": map.world.bounds}, "vehicles": members, "max_time": 90});
        let req: hybrid_dwa::api::FleetRequest = serde_json::from_value(req).unwrap();
        // Starts that overlap a tree or each other are refused: not a fleet to fly.
        let Ok(r) = Engine::default().fleet(&req, None) else { return Ok(()) };
        for (i, v) in r.vehicles.iter().enumerate() {
            prop_assert!(v.outcome != Outcome::Collided && v.outcome != Outcome::Struck, "vehicle {i}: {:?}", v.outcome);
            prop_assert!(v.min_clearance > 0.0, "vehicle {i}: min clearance {}", v.min_clearance);
        }
        let closest = r.closest_approach.unwrap();
        prop_assert!(closest.distance > 0.0, "vehicles {:?} touched at t = {}: {}", closest.between, closest.t, closest.distance);
    }

    /// Single cycles from random free states: the command is in the space, admissible candidates
    /// exist, and planning twice gives the same reply.
    #[test]
    fn single_cycles_are_deterministic(family in family(), seed in 0u64..1000, mode in mode(),
                                       x in 0.0f64..240.0, y in -60.0f64..60.0, vx in 0.0f64..30.0, vy in -5.0f64..5.0) {
        let sc = generate(family, seed, 1).request;
        let engine = Engine::default();
        let map = engine.map(&sc.world, 10.0, 0.25).unwrap();
        let vy = if vx > 15.0 { 0.0 } else { vy };
        prop_assume!(map.world.distance(x, y) > sc.vehicle.radius + 1.0);
        // Far enough from everything to brake to rest whatever the heading (1 m to spare for the
        // field's pessimism)? Then the stop command at least must be admissible.
        let reach = braking_distance_bound(&sc.vehicle, &Velocity::new(vx, vy, 0.0), sc.planner.dt);
        let can_stop = map.world.distance(x, y) - sc.vehicle.radius > reach + 1.0;
        let mut planner = sc.planner.clone();
        planner.mode = mode;
        let req = PlanRequest {
            origin: None,
            route: Vec::new(),
            vehicle: sc.vehicle.clone(),
            planner,
            world: sc.world.clone(),
            state: StateSpec { position: [x, y], heading: 0.0, velocity: Velocity::new(vx, vy, 0.0) },
            goal: sc.goal,
            evaluation: false,
            stamp: None,
            deadline: None,
        };
        let a = engine.plan(&req).unwrap();
        let b = engine.plan(&req).unwrap();
        prop_assert!(in_space(mode, &req.vehicle, &a.command));
        prop_assert_eq!(serde_json::to_value(&a).unwrap(), serde_json::to_value(&b).unwrap());
        if can_stop {
            prop_assert_eq!(a.status, hybrid_dwa::planner::PlanStatus::Ok);
        }
    }
}

proptest! {
    // Fewer: each candidate steps the whole coupled model (no shared tables), several times the cost.
    #![proptest_config(ProptestConfig { cases: cases(8), ..ProptestConfig::default() })]

    /// The same flights with the state-space response model (`vehicle.model = state_space`): no
    /// contact from a safe start, commands in the search space, the turn rate inside omega_max and
    /// the side slip small above the transition speed (the pedal coordinates the turn), and the
    /// same input gives the same flight.
    #[test]
    fn state_space_flights_stay_clear(family in family(), seed in 0u64..1000, mode in mode(),
                                      speed in 0.0f64..15.0, heading in -0.6f64..0.6) {
        let mut req = flight_request(family, seed, mode, speed, heading);
        req.vehicle.model = ResponseModel::StateSpace;
        let engine = Engine::default();
        prop_assume!(safe_start(&engine, &req));
        let r = fly_clear(&engine, &req)?;
        for p in &r.trajectory {
            let v = p.velocity;
            prop_assert!(v.omega.abs() <= req.vehicle.omega_max + 1e-12, "{v:?}");
            // Above the transition the pedal drives the side slip out; what is left is the transient
            // of a turn that reverses or crosses the transition, largest where the vehicle slows
            // through it while reversing. On 216 flights of seeds 500..506 (every family and mode,
            // starts 0-12.5 m/s of 30) and the robot-sized vehicle's posts seeds 416 and 419 the peak
            // was 0.25 vy_max on both vehicles (3.9 degrees of side slip on the paper's, 12.6 at
            // 1.1 m/s on the robot). Bounded at half vy_max: a loop that let the slip build would not pass it.
            if v.vx > req.vehicle.transition_speed {
                prop_assert!(v.vy.abs() < 0.5 * req.vehicle.vy_max, "lateral speed {} at {v:?}", v.vy);
            }
        }
        let again = engine.simulate(&req, None).unwrap();
        prop_assert_eq!(r.trajectory.len(), again.trajectory.len());
        for (a, b) in r.trajectory.iter().zip(&again.trajectory) {
            prop_assert_eq!(a.position, b.position);
        }
    }
}

/// A star-shaped outline about the body origin (so simple, and holding the origin): `n` vertices
/// at jittered bearings, each at a fraction of `reach`, concave wherever the fractions dip.
fn outline(reach: f64, fractions: &[(f64, f64)]) -> hybrid_dwa::world::Outline {
    let n = fractions.len() as f64;
    let body = fractions
        .iter()
        .enumerate()
        .map(|(k, &(jitter, fraction))| {
            // Bearings spread within 0.4 of their slot: neighbouring gaps stay under pi for n >= 3.
            let a = (k as f64 + 0.4 * jitter) * std::f64::consts::TAU / n;
            [reach * fraction * a.cos(), reach * fraction * a.sin()]
        })
        .collect();
    hybrid_dwa::world::Outline::new(body)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(16), ..ProptestConfig::default() })]

    /// Polygon footprints, convex and concave, at both vehicle scales (the posts family flies the
    /// robot) from every heading: the outline rotates along every rollout and braking path, and no
    /// flight from a safe start touches anything, measured from the outline.
    #[test]
    fn outline_flights_stay_clear(family in family(), seed in 0u64..1000, mode in mode(),
                                  speed in 0.0f64..15.0, heading in -std::f64::consts::PI..std::f64::consts::PI,
                                  fractions in prop::collection::vec((0.0f64..1.0, 0.35f64..1.0), 3..9)) {
        let mut req = flight_request(family, seed, mode, speed, heading);
        // Inside the disc the maps were generated for, so that a way through exists.
        let shape = outline(req.vehicle.radius, &fractions);
        req.vehicle.footprint = Some(shape);
        req.max_time = 40.0;
        let engine = Engine::default();
        prop_assume!(safe_start(&engine, &req));
        let r = fly_clear(&engine, &req)?;
        for p in &r.trajectory {
            prop_assert!(p.clearance > 0.0, "{p:?}");
        }
    }
}
