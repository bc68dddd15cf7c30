//! The built-in scenarios flown in all three modes, as a ground station would over the engine:
//! nobody ever touches an obstacle, the hybrid planner reaches the target on every map, and the
//! outcomes the paper reports hold in shape: on the S-shaped passage all three arrive, the hybrid
//! within 5 % of the fastest; in front of the wall the paper's non-holonomic DWA (`progress`) stops while
//! the hybrid side-steps and arrives. The three encounters with a moving obstacle are held to passive safety: no mode drives
//! into anything, and the hybrid planner arrives.

use hybrid_dwa::api::Engine;
use hybrid_dwa::scenarios;
use hybrid_dwa::sim::Outcome;
use hybrid_dwa::window::Mode;

fn fly(name: &str, mode: Mode) -> hybrid_dwa::api::SimulateReply {
    fly_with(name, mode, |_| ())
}

/// The scenario flown in `mode`, its request changed by `edit` first.
fn fly_with(
    name: &str,
    mode: Mode,
    edit: impl FnOnce(&mut hybrid_dwa::api::SimulateRequest),
) -> hybrid_dwa::api::SimulateReply {
    let mut req = scenarios::by_name(name).expect("built-in scenario").request;
    req.planner.mode = mode;
    edit(&mut req);
    Engine::default().simulate(&req, None).expect("scenario is a valid request")
}

fn check_all_modes(name: &str) {
    for mode in Mode::ALL {
        let r = fly(name, mode);
        assert_ne!(r.outcome, Outcome::Collided, "{name}/{}: collided", mode.name());
        assert!(r.min_clearance > 0.0, "{name}/{}: min clearance {}", mode.name(), r.min_clearance);
        assert!(r.trajectory.iter().all(|p| p.clearance > 0.0), "{name}/{}: a recorded step touches", mode.name());
        if mode == Mode::Hybrid {
            assert_eq!(r.outcome, Outcome::Reached, "{name}: the hybrid planner must reach the target");
            let last = r.trajectory.last().unwrap();
            let goal = scenarios::by_name(name).unwrap().request.goal;
            let d = (last.position[0] - goal.position[0]).hypot(last.position[1] - goal.position[1]);
            assert!(d <= goal.radius, "{name}: ends {d} m from the target");
        }
    }
}

#[test]
fn aligned_obstacles() {
    check_all_modes("aligned");
}

#[test]
fn narrow_passage() {
    check_all_modes("narrow-passage");
}

#[test]
fn wall_before_target() {
    check_all_modes("wall-before-target");
}

#[test]
fn s_passage() {
    check_all_modes("s-passage");
    let times: Vec<(Mode, f64)> = Mode::ALL
        .into_iter()
        .map(|mode| {
            let r = fly("s-passage", mode);
            assert_eq!(r.outcome, Outcome::Reached, "s-passage/{}: {:?}", mode.name(), r.outcome);
            (mode, r.time)
        })
        .collect();
    // The paper has the hybrid first, and it is (22.0 s against 22.2 s), but by a margin a change
    // elsewhere can flip (it was 0.8 s behind before the TRC exit at the acceleration limit): we
    // hold it to the suite's dominance rule, within 1.05 x the best other mode.
    let hybrid = times.iter().find(|(m, _)| *m == Mode::Hybrid).unwrap().1;
    let others = times.iter().filter(|(m, _)| *m != Mode::Hybrid).map(|(_, t)| *t).fold(f64::INFINITY, f64::min);
    assert!(hybrid <= 1.05 * others, "s-passage: hybrid {hybrid} s, more than 1.05 x the others' best {others} s");
}

#[test]
fn in_front_of_the_wall_the_paper_planner_stops_without_lateral_speed_and_the_hybrid_side_steps_through() {
    // Paper Fig. 15-16 is a claim about its local planner (our `progress` objective): the
    // non-holonomic DWA stops in front of the wall, the hybrid side-steps and arrives.
    let fly_progress = |mode| {
        fly_with("wall-before-target", mode, |req| {
            req.planner.objective = hybrid_dwa::objective::ObjectiveKind::Progress
        })
    };
    let hybrid = fly_progress(Mode::Hybrid);
    let nonholonomic = fly_progress(Mode::Nonholonomic);
    assert_eq!(hybrid.outcome, Outcome::Reached);
    assert!(
        hybrid.stats.max_lateral_speed > 1.0,
        "the hybrid never side-stepped: |vy| <= {}",
        hybrid.stats.max_lateral_speed
    );
    assert_ne!(
        nonholonomic.outcome,
        Outcome::Reached,
        "the paper's non-holonomic DWA got past the wall ({} s)",
        nonholonomic.time
    );
    // With the default objective both get round; the hybrid still side-steps on the way.
    let hybrid = fly("wall-before-target", Mode::Hybrid);
    assert_eq!(hybrid.outcome, Outcome::Reached);
    assert!(
        hybrid.stats.max_lateral_speed > 1.0,
        "default objective: the hybrid never side-stepped: |vy| <= {}",
        hybrid.stats.max_lateral_speed
    );
}

#[test]
fn the_paper_objective_never_collides_either() {
    for s in scenarios::builtin() {
        for mode in Mode::ALL {
            let mut req = s.request.clone();
            req.planner.mode = mode;
            req.planner.objective = hybrid_dwa::objective::ObjectiveKind::Paper;
            let r = Engine::default().simulate(&req, None).unwrap();
            assert_ne!(r.outcome, Outcome::Collided, "{}/{} paper objective collided", s.name, mode.name());
            // Run down at rest or moving away by a moving obstacle is the one contact passive safety allows.
            if r.outcome != Outcome::Struck {
                assert!(
                    r.min_clearance > 0.0,
                    "{}/{}: {:?} with min clearance {}",
                    s.name,
                    mode.name(),
                    r.outcome,
                    r.min_clearance
                );
            }
        }
    }
}

#[test]
fn the_holonomic_planner_never_exceeds_the_transition_speed_and_holds_heading() {
    let r = fly("aligned", Mode::Holonomic);
    let start = r.trajectory[0].heading;
    for p in &r.trajectory {
        assert!(p.command.vx <= 15.0 && p.command.omega == 0.0, "command {:?}", p.command);
        assert!((p.heading - start).abs() < 1e-9, "heading moved to {}", p.heading);
    }
}

/// The `navigation` objective (progress along the shortest obstacle-free path) flies the hybrid
/// planner out of the dead end that traps the straight-line objective, without touching anything.
#[test]
fn the_navigation_objective_escapes_a_dead_end() {
    use hybrid_dwa::objective::ObjectiveKind;
    use hybrid_dwa::suite::{Family, generate};
    let engine = Engine::default();
    for index in 0..3 {
        let mut req = generate(Family::DeadEnd, 1, index).request;
        req.planner.mode = Mode::Hybrid;
        req.planner.objective = ObjectiveKind::Navigation;
        let path = engine.simulate(&req, None).unwrap();
        assert_eq!(path.outcome, Outcome::Reached, "dead_end-1-{index}: navigation did not reach");
        assert!(path.min_clearance > 0.0);
    }
}

#[test]
fn with_a_still_clock_a_simulation_is_the_same_bytes_every_time() {
    let req = scenarios::by_name("narrow-passage").unwrap().request;
    let run = |engine: Engine| serde_json::to_string(&engine.simulate(&req, None).unwrap()).unwrap();
    let still = || Engine::default().with_clock(hybrid_dwa::sim::no_clock);
    assert_eq!(run(still()), run(still()));
    // The wall clock is the default, and it is what differs: the flights themselves are equal.
    let timed: serde_json::Value = serde_json::from_str(&run(Engine::default())).unwrap();
    let untimed: serde_json::Value = serde_json::from_str(&run(still())).unwrap();
    assert_eq!(timed["trajectory"], untimed["trajectory"]);
    assert!(timed["stats"]["plan_time_us"]["median"].as_u64().unwrap() > 0);
    assert_eq!(untimed["stats"]["plan_time_us"]["median"], 0);
}

/// An encounter with a moving obstacle: no mode ever drives into anything (a vehicle run down at rest
/// or moving away is `struck`, which passive safety allows), and the hybrid planner arrives.
fn check_encounter(name: &str) {
    for mode in Mode::ALL {
        let r = fly(name, mode);
        assert_ne!(r.outcome, Outcome::Collided, "{name}/{}: collided", mode.name());
        if r.outcome != Outcome::Struck {
            assert!(
                r.min_clearance > 0.0,
                "{name}/{}: {:?} with min clearance {}",
                mode.name(),
                r.outcome,
                r.min_clearance
            );
        }
    }
    assert_eq!(fly(name, Mode::Hybrid).outcome, Outcome::Reached, "{name}: the hybrid planner must reach the target");
}

#[test]
fn crossing_aircraft() {
    check_encounter("crossing-aircraft");
}

#[test]
fn head_on() {
    check_encounter("head-on");
    // The holonomic vehicle cannot turn away: it used to brake to rest in the aircraft's path and
    // be run down there; a way to rest must now stay off that path for the horizon after, so it
    // side-steps while there is time.
    assert_eq!(fly("head-on", Mode::Holonomic).outcome, Outcome::Reached, "head-on/holonomic");
}

#[test]
fn overtaking() {
    check_encounter("overtaking");
}
