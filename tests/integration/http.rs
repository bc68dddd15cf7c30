//! The HTTP service driven as a ground station would: a real server on an ephemeral loopback port,
//! a real HTTP client, every route, every class of bad input, the caps, saturation, the token and a
//! graceful shutdown.

use crate::common::{Server, plan_request, post, scenario};
use hybrid_dwa::api::Limits;
use hybrid_dwa::server::Config;
use serde_json::{Value, json};

fn client() -> reqwest::Client {
    reqwest::Client::new()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_scenarios_metrics_and_the_page() {
    let s = Server::default().await;
    let c = client();
    let r = c.get(s.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 200);

    let list: Value = c.get(s.url("/v1/scenarios")).send().await.unwrap().json().await.unwrap();
    let names: Vec<&str> = list.as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["aligned", "narrow-passage", "wall-before-target", "s-passage", "crossing-aircraft", "head-on", "overtaking"]
    );
    assert!(list[1]["request"]["world"]["obstacles"].as_array().unwrap().len() == 299);

    let page = c.get(s.url("/")).send().await.unwrap();
    assert_eq!(page.status(), 200);
    assert!(page.headers()["content-type"].to_str().unwrap().starts_with("text/html"));
    assert!(page.text().await.unwrap().contains("<canvas"));
    let js = c.get(s.url("/js/app.js")).send().await.unwrap();
    assert_eq!(js.status(), 200);
    assert!(js.headers()["content-type"].to_str().unwrap().starts_with("text/javascript"));
    assert_eq!(c.get(s.url("/nope.js")).send().await.unwrap().status(), 404);

    post(&c, &s.url("/v1/plan"), &plan_request("aligned")).await;
    let metrics = c.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains(r#"hdwa_requests_total{route="/v1/plan",status="200"} 1"#), "{metrics}");
    assert!(metrics.contains(r#"hdwa_plan_seconds_count{route="/v1/plan"} 1"#));
    assert!(metrics.contains(r#"hdwa_in_flight{source="http"} 0"#));
    assert!(metrics.contains("hdwa_rejected_total"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_in_each_mode_and_the_evaluation_map() {
    let s = Server::default().await;
    let c = client();
    for mode in ["holonomic", "nonholonomic", "hybrid"] {
        let mut req = plan_request("narrow-passage");
        req["planner"]["mode"] = json!(mode);
        let (status, _, r) = post(&c, &s.url("/v1/plan"), &req).await;
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["status"], "ok");
        let cmd: Vec<f64> = serde_json::from_value(r["command"].clone()).unwrap();
        match mode {
            "holonomic" => assert!(cmd[2] == 0.0 && cmd[0] <= 15.0),
            "nonholonomic" => assert_eq!(cmd[1], 0.0),
            _ => assert!(cmd[0] <= 15.0 || cmd[1] == 0.0),
        }
        assert_eq!(r["predicted"].as_array().unwrap().len(), 25, "horizon 5 s at dt 0.2 s");
        for term in ["arrival", "distance", "hysteresis", "total"] {
            assert!(r["score"][term].is_f64(), "score.{term} missing: {}", r["score"]);
        }
        assert!(r.get("evaluation").is_none(), "evaluation only when asked");
        let evaluated = r["candidates"]["evaluated"].as_u64().unwrap();
        assert!(evaluated > 100);
    }
    let mut req = plan_request("narrow-passage");
    req["evaluation"] = json!(true);
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &req).await;
    assert_eq!(status, 200);
    let ev = r["evaluation"].as_array().unwrap();
    assert_eq!(ev.len() as u64, r["candidates"]["evaluated"].as_u64().unwrap());
    let admissible = ev.iter().filter(|e| e["admissible"] == true).count() as u64;
    assert_eq!(admissible, r["candidates"]["admissible"].as_u64().unwrap());
    // The chosen command is the best admissible entry of the map that is not deferred (from hover
    // the hybrid's side-steps must arrive sooner, and the hold at rest is a fixed point).
    assert!(ev.iter().any(|e| e["deferred"] == true), "nothing deferred from hover");
    let best = ev
        .iter()
        .filter(|e| e["admissible"] == true && e["deferred"] == false)
        .map(|e| e["total"].as_f64().unwrap())
        .fold(f64::MIN, f64::max);
    assert!((best - r["score"]["total"].as_f64().unwrap()).abs() < 1e-12);
    assert!(ev.iter().any(|e| e["command"] == r["command"] && e["deferred"] == false));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn simulate_a_scenario() {
    let s = Server::default().await;
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &scenario("aligned")).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached");
    let traj = r["trajectory"].as_array().unwrap();
    assert_eq!(traj.len() as u64, r["stats"]["steps"].as_u64().unwrap());
    assert!(r["time"].as_f64().unwrap() > 0.0 && r["path_length"].as_f64().unwrap() > 250.0);
    assert!(r["min_clearance"].as_f64().unwrap() > 0.0);
    assert!(
        r["stats"]["plan_time_us"]["median"].as_u64().unwrap() <= r["stats"]["plan_time_us"]["p99"].as_u64().unwrap()
    );
    // An empty map with no bounds is clear everywhere: still a number on the wire.
    let empty = json!({"world": {"obstacles": []}, "start": {"position": [0, 0]}, "goal": {"position": [60, 0]}});
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &empty).await;
    assert_eq!(status, 200);
    assert!(r["min_clearance"].is_f64(), "{}", r["min_clearance"]);
}

/// A heavy vehicle (brakes at 1.5 m/s^2 behind a 3 m footprint) at 5 m/s, 8 m short of a wall it
/// needs 13 m to stop for: an unsafe state, as a ground station may send one after a gust. Braking
/// straight ahead, the planner's answer before, hit the wall 3.2 s later in every mode; the
/// candidate that keeps clear longest curves away, and every mode flies on to the target.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn from_an_unsafe_state_the_planner_curves_away_instead_of_braking_into_a_wall() {
    let s = Server::default().await;
    let vehicle = json!({"vx_max": 25, "vy_max": 3, "ax_max": 1.5, "ay_max": 1.0, "omega_max": 0.3, "omega_dot_max": 0.4,
                         "transition_speed": 12, "radius": 3.0});
    let world = json!({"obstacles": [{"type": "rectangle", "center": [12, 3], "size": [2, 10]}]});
    let state = json!({"position": [0, 0], "heading": 0, "velocity": [5, 0, 0]});
    let goal = json!({"position": [100, 0], "radius": 5});
    for mode in ["holonomic", "nonholonomic", "hybrid"] {
        let planner = json!({"mode": mode});
        let body = json!({"vehicle": vehicle, "planner": planner, "world": world, "state": state, "goal": goal});
        let (status, _, r) = post(&client(), &s.url("/v1/plan"), &body).await;
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["status"], "no_admissible_command", "{mode}: {r}");
        assert_ne!(r["command"], json!([0.0, 0.0, 0.0]), "{mode}: braking straight into the wall");
        let body = json!({"vehicle": vehicle, "planner": planner, "world": world, "start": state, "goal": goal, "max_time": 120});
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &body).await;
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["outcome"], "reached", "{mode}: min clearance {}", r["min_clearance"]);
        assert!(r["min_clearance"].as_f64().unwrap() > 0.0, "{mode}: {}", r["min_clearance"]);
    }
}

/// A heading-held vehicle that sidesteps slowly (2 m/s lateral, 10 m/s forward) toward a target
/// 150 m ahead and 60 m to its side, in an empty fenced field: it needs 30 s of lateral flight, so it
/// must hold its forward speed down or drift past the target, which it can never come back to
/// without flying backward. It flew on at 10 m/s and ended against the fence 45 m past the target;
/// now it keeps the target reachable and arrives. The other modes, which turn, arrive sooner.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_sidestepper_holds_its_forward_speed_down_for_a_target_far_to_its_side() {
    let s = Server::default().await;
    let vehicle = json!({"vx_max": 20, "vy_max": 2, "ax_max": 1, "ay_max": 0.8, "omega_max": 0.15, "omega_dot_max": 0.2,
                         "transition_speed": 10, "radius": 1.5, "tau_x": 1.5, "tau_y": 1.5, "tau_omega": 1.0});
    let world = json!({"obstacles": [], "bounds": {"min": [-20, -80], "max": [200, 20]}});
    let start = json!({"position": [0, 0], "heading": 0, "velocity": [0, 0, 0]});
    let goal = json!({"position": [150, -60], "radius": 5});
    let mut times = std::collections::HashMap::new();
    for mode in ["holonomic", "nonholonomic", "hybrid"] {
        let body = json!({"vehicle": vehicle, "planner": {"mode": mode}, "world": world, "start": start, "goal": goal, "max_time": 200});
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &body).await;
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["outcome"], "reached", "{mode}: {} after {} s", r["outcome"], r["time"]);
        let last = r["trajectory"].as_array().unwrap().last().unwrap()["position"].clone();
        let miss = (last[0].as_f64().unwrap() - 150.0).hypot(last[1].as_f64().unwrap() + 60.0);
        assert!(miss <= 5.0, "{mode}: ends {miss} m from the target");
        times.insert(mode, r["time"].as_f64().unwrap());
    }
    assert!(times["hybrid"] < times["holonomic"], "{times:?}");
}

/// A slow turner (0.15 rad/s, 1 m/s^2) at 20 m/s with its target 72 m off to the right, inside its
/// turn circle (133 m at that speed): it cannot get there but by going round, gaining nothing for
/// longer than half a turn at top speed (21 s), which the stall rule used to allow before calling
/// such a flight stalled. The window now spans a whole turn, and both turning modes arrive.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_turner_that_must_go_round_is_not_called_stalled_on_the_way() {
    let s = Server::default().await;
    let vehicle = json!({"vx_max": 20, "vy_max": 2, "ax_max": 1, "ay_max": 0.8, "omega_max": 0.15, "omega_dot_max": 0.2,
                         "transition_speed": 10, "radius": 1.5, "tau_x": 1.5, "tau_y": 1.5, "tau_omega": 1.0});
    let world = json!({"obstacles": [], "bounds": {"min": [-300, -300], "max": [400, 400]}});
    let start = json!({"position": [0, 0], "heading": 0, "velocity": [20, 0, 0]});
    let goal = json!({"position": [60, 40], "radius": 5});
    for mode in ["nonholonomic", "hybrid"] {
        let body = json!({"vehicle": vehicle, "planner": {"mode": mode}, "world": world, "start": start, "goal": goal, "max_time": 300});
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &body).await;
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["outcome"], "reached", "{mode}: {} after {} s", r["outcome"], r["time"]);
        // The longest stretch without getting a metre (the stall rule's progress, two thirds of
        // the radius) closer than ever before.
        let (mut best, mut since, mut longest) = (f64::INFINITY, 0.0, 0.0f64);
        for p in r["trajectory"].as_array().unwrap() {
            let (t, x, y) =
                (p["t"].as_f64().unwrap(), p["position"][0].as_f64().unwrap(), p["position"][1].as_f64().unwrap());
            let d = (x - 60.0).hypot(y - 40.0);
            if d < best - 1.0 {
                (best, since) = (d, t);
            }
            longest = longest.max(t - since);
        }
        assert!(longest > 21.0, "{mode}: went round in {longest} s, not a test of the window");
    }
}

/// GET /v1/objectives names exactly the terms a plan of each objective scores, and weighting every
/// listed term at its listed default is the same as leaving the weights out.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_objectives_list_the_terms_replies_score() {
    let s = Server::default().await;
    let c = client();
    let list: Value = c.get(s.url("/v1/objectives")).send().await.unwrap().json().await.unwrap();
    let kinds: Vec<&str> = list.as_array().unwrap().iter().map(|o| o["objective"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["paper", "progress", "navigation"]);
    let scored = |m: &Value, skip: &[&str]| -> Vec<String> {
        let mut k: Vec<String> =
            m.as_object().unwrap().keys().filter(|k| !skip.contains(&k.as_str())).cloned().collect();
        k.sort_unstable();
        k
    };
    for o in list.as_array().unwrap() {
        let terms = o["terms"].as_array().unwrap();
        let mut names: Vec<String> = terms.iter().map(|t| t["name"].as_str().unwrap().to_string()).collect();
        names.sort_unstable();
        let mut req = plan_request("aligned");
        req["planner"]["objective"] = o["objective"].clone();
        req["evaluation"] = json!(true);
        let (status, _, plain) = post(&c, &s.url("/v1/plan"), &req).await;
        assert_eq!(status, 200, "{plain}");
        assert_eq!(scored(&plain["score"], &["total"]), names, "{}", o["objective"]);
        for e in plain["evaluation"].as_array().unwrap() {
            assert_eq!(scored(e, &["command", "admissible", "straightened", "deferred", "total"]), names);
        }
        req["planner"]["weights"] = terms
            .iter()
            .map(|t| (t["name"].as_str().unwrap().to_string(), t["weight"].clone()))
            .collect::<serde_json::Map<_, _>>()
            .into();
        let (status, _, weighted) = post(&c, &s.url("/v1/plan"), &req).await;
        assert_eq!(status, 200, "{weighted}");
        assert_eq!(
            (&weighted["command"], &weighted["score"]),
            (&plain["command"], &plain["score"]),
            "{}",
            o["objective"]
        );
    }
}

/// (request mutation, expected status, expected field)
fn bad_inputs() -> Vec<(&'static str, Value, u16, Option<&'static str>)> {
    let base = plan_request("aligned");
    let with = |f: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        f(&mut v);
        v
    };
    vec![
        ("wrong type", with(&|v| v["planner"]["dt"] = json!("fast")), 400, Some("planner.dt")),
        ("zero dt", with(&|v| v["planner"]["dt"] = json!(0)), 400, Some("planner.dt")),
        ("negative radius", with(&|v| v["vehicle"]["radius"] = json!(-1)), 400, Some("vehicle.radius")),
        ("huge number", with(&|v| v["state"]["heading"] = json!(1e300)), 400, Some("state.heading")),
        ("unknown mode", with(&|v| v["planner"]["mode"] = json!("rocket")), 400, Some("planner.mode")),
        ("unknown field", with(&|v| v["planner"]["horizn"] = json!(5)), 400, Some("planner.horizn")),
        (
            "unknown weight",
            with(&|v| v["planner"]["weights"] = json!({"heading": 1, "foo": 1})),
            400,
            Some("planner.weights.foo"),
        ),
        (
            "negative weight",
            with(&|v| v["planner"]["weights"] = json!({"distance": -0.5})),
            400,
            Some("planner.weights.distance"),
        ),
        (
            "unknown obstacle type",
            with(&|v| v["world"]["obstacles"][0] = json!({"type": "hexagon"})),
            400,
            Some("world.obstacles.0.type"),
        ),
        (
            "bad circle radius",
            with(&|v| v["world"]["obstacles"][1]["radius"] = json!(0)),
            400,
            Some("world.obstacles.1.radius"),
        ),
        (
            "radius of the wrong type",
            with(&|v| v["world"]["obstacles"][2]["radius"] = json!("big")),
            400,
            Some("world.obstacles.2.radius"),
        ),
        (
            "vertex of the wrong shape",
            with(&|v| {
                v["world"]["obstacles"][0] = json!({"type": "polygon", "vertices": [[0, 50], [10, 50, 3], [5, 60]]})
            }),
            400,
            Some("world.obstacles.0.vertices.1"),
        ),
        (
            "degenerate polygon",
            with(&|v| {
                v["world"]["obstacles"][0] = json!({"type": "polygon", "vertices": [[0, 50], [10, 50], [20, 50]]})
            }),
            400,
            Some("world.obstacles.0.vertices"),
        ),
        (
            "self-intersecting polygon",
            with(&|v| {
                v["world"]["obstacles"][0] =
                    json!({"type": "polygon", "vertices": [[100, 50], [110, 60], [110, 50], [100, 60]]})
            }),
            400,
            Some("world.obstacles.0.vertices"),
        ),
        ("start inside an obstacle", with(&|v| v["state"]["position"] = json!([150, 2])), 400, Some("state.position")),
        ("goal inside an obstacle", with(&|v| v["goal"]["position"] = json!([150, 2])), 400, Some("goal.position")),
        ("start outside the bounds", with(&|v| v["state"]["position"] = json!([-100, 0])), 400, Some("state.position")),
        ("inverted bounds", with(&|v| v["world"]["bounds"]["min"] = json!([400, 0])), 400, Some("world.bounds")),
        ("vx_min above zero", with(&|v| v["vehicle"]["vx_min"] = json!(3)), 400, Some("vehicle.vx_min")),
        (
            "candidates over the cap",
            with(&|v| v["planner"]["turn_rate_resolution"] = json!(1e-5)),
            413,
            Some("planner.turn_rate_resolution"),
        ),
        ("rollout over the cap", with(&|v| v["planner"]["horizon"] = json!(500)), 413, Some("planner.horizon")),
        ("unknown search", with(&|v| v["planner"]["search"] = json!("greedy")), 400, Some("planner.search")),
        (
            "missing state",
            with(&|v| {
                v.as_object_mut().unwrap().remove("state");
            }),
            400,
            None,
        ),
    ]
}

/// The hybrid searches its grid coarse to fine by default: a fraction of the candidates, but both
/// subsets (vy = 0 and omega = 0) whole; `"search": "exhaustive"` evaluates every one.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_hybrid_searches_coarse_to_fine_and_keeps_both_subsets_whole() {
    let s = Server::default().await;
    let c = client();
    // In the passage at 8 m/s, where sidestepping and turning both count.
    let map = |search: Option<&str>| {
        let mut req = plan_request("narrow-passage");
        req["state"]["velocity"] = json!([8.0, 0.0, 0.0]);
        req["evaluation"] = json!(true);
        if let Some(search) = search {
            req["planner"]["search"] = json!(search);
        }
        req
    };
    let (_, _, coarse) = post(&c, &s.url("/v1/plan"), &map(None)).await;
    let (_, _, every) = post(&c, &s.url("/v1/plan"), &map(Some("exhaustive"))).await;
    assert_eq!((coarse["status"].as_str(), every["status"].as_str()), (Some("ok"), Some("ok")), "{coarse} {every}");
    let commands = |r: &Value| -> Vec<(Vec<f64>, bool)> {
        r["evaluation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| (serde_json::from_value(e["command"].clone()).unwrap(), e["straightened"] == true))
            .collect()
    };
    let (coarse_map, every_map) = (commands(&coarse), commands(&every));
    assert_eq!(every_map.len() as u64, every["candidates"]["evaluated"].as_u64().unwrap());
    assert!(coarse_map.len() * 2 < every_map.len(), "{} of {} rollouts", coarse_map.len(), every_map.len());
    for (command, straightened) in &every_map {
        let subset = command[1] == 0.0 || command[2] == 0.0;
        assert!(!subset || coarse_map.contains(&(command.clone(), *straightened)), "{command:?} belongs to a subset");
    }
    assert!(coarse_map.iter().all(|c| every_map.contains(c)), "only the grid's candidates");
}

/// A hybrid side-step begun from straight flight that gives up forward speed must arrive sooner
/// than the best forward command: those that would not are marked `deferred` and never chosen
/// while another candidate is admissible. Before the wall (the state of the hybrid's own flight at
/// 9.6 s) the side-step round it arrives sooner and is flown; in the open passage at 16 m/s none does.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_side_step_that_would_not_arrive_sooner_is_deferred() {
    let s = Server::default().await;
    let c = client();
    let plan = |name: &str, position: [f64; 2], heading: f64, velocity: [f64; 3]| {
        let mut req = plan_request(name);
        req["state"] = json!({ "position": position, "heading": heading, "velocity": velocity });
        req["evaluation"] = json!(true);
        req
    };
    let wall = plan("wall-before-target", [209.88, -9.33], -0.239, [17.21, 0.0, -0.168]);
    let passage = plan("narrow-passage", [0.0, -40.0], 0.0, [16.0, 0.0, 0.0]);
    for (name, req, side_steps) in [("wall", wall, true), ("passage", passage, false)] {
        let (status, _, r) = post(&c, &s.url("/v1/plan"), &req).await;
        assert_eq!(status, 200, "{name}: {r}");
        let ev = r["evaluation"].as_array().unwrap();
        let vx = req["state"]["velocity"][0].as_f64().unwrap();
        let deferred: Vec<&Value> = ev.iter().filter(|e| e["deferred"] == true).collect();
        assert!(!deferred.is_empty(), "{name}: nothing deferred");
        for e in &deferred {
            let (cvx, cvy) = (e["command"][0].as_f64().unwrap(), e["command"][1].as_f64().unwrap());
            assert!(cvy != 0.0 && cvx < vx, "{name}: deferred {} is not a slowing side-step", e["command"]);
        }
        let chosen: Vec<&Value> =
            ev.iter().filter(|e| e["command"] == r["command"] && e["admissible"] == true).collect();
        assert!(
            !chosen.is_empty() && chosen.iter().any(|e| e["deferred"] == false),
            "{name}: chose a deferred command {}",
            r["command"]
        );
        let lateral = r["command"][1].as_f64().unwrap();
        assert_eq!(lateral != 0.0, side_steps, "{name}: command {}", r["command"]);
    }
}

/// A heading-held vehicle came to rest 4.5 m from the nearest obstacle and 183 m from its target,
/// and held still for good: every command that moved passed some obstacle nearer than the distance
/// term asks for. Holding still at rest where nothing moves is a fixed point of the closed loop
/// (`fixed_point`): it is deferred, so the flight goes on, and the plan at that point of rest says so.
/// Among moving obstacles waiting can make room, and the hold is scored like any command.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_vehicle_at_rest_where_nothing_moves_does_not_hold_still() {
    use hybrid_dwa::suite::{Family, generate_for};
    let s = Server::default().await;
    let c = client();
    // One of the random vehicles the planner was tried on (docs/decisions.md, "A hold at rest is a fixed point").
    let vehicle = serde_json::from_value(json!({"vx_max": 36.4, "vy_max": 11.8, "ax_max": 4.29, "ay_max": 1.46, "omega_max": 1.06,
        "omega_dot_max": 2.41, "transition_speed": 14.48, "radius": 1.59, "tau_x": 1.06, "tau_y": 1.2, "tau_omega": 0.88, "vx_min": -4.34}))
    .unwrap();
    let map = generate_for(Family::SPassage, 7700, 1, &vehicle).unwrap();
    let mut body = serde_json::to_value(&map.request).unwrap();
    body["planner"]["mode"] = json!("holonomic");
    let (status, _, r) = post(&c, &s.url("/v1/simulate"), &body).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached", "{} after {} s", r["outcome"], r["time"]);

    // Where it used to stop.
    let mut plan = body.clone();
    for k in ["start", "max_time"] {
        plan.as_object_mut().unwrap().remove(k);
    }
    plan["state"] = json!({"position": [74.15, 47.95], "heading": 0.0, "velocity": [0, 0, 0]});
    plan["evaluation"] = json!(true);
    let hold = |r: &Value| {
        r["evaluation"].as_array().unwrap().iter().find(|e| e["command"] == json!([0.0, 0.0, 0.0])).cloned().unwrap()
    };
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &plan).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(hold(&r)["deferred"], true, "{}", hold(&r));
    assert_ne!(r["command"], json!([0.0, 0.0, 0.0]));
    // At rest on the target itself, holding still is what was asked for.
    let mut there = plan.clone();
    there["state"]["position"] = plan["goal"]["position"].clone();
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &there).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(hold(&r)["deferred"], false, "{}", hold(&r));
    // A moving obstacle far off: the hold is a command like any other.
    plan["world"]["obstacles"]
        .as_array_mut()
        .unwrap()
        .push(json!({"type": "circle", "center": [260.0, 80.0], "radius": 1, "velocity": [0, 1]}));
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &plan).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(hold(&r)["deferred"], false, "{}", hold(&r));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_a_4xx_naming_the_field() {
    let s = Server::default().await;
    let c = client();
    for (what, body, status, field) in bad_inputs() {
        let (got, _, r) = post(&c, &s.url("/v1/plan"), &body).await;
        assert_eq!(got, status, "{what}: {r}");
        let e = &r["error"];
        assert!(e["code"].is_string() && e["message"].is_string(), "{what}: {r}");
        if let Some(f) = field {
            assert_eq!(e["field"], f, "{what}: {r}");
        }
    }
    // An unknown weight's message names the terms there are.
    let mut body = plan_request("aligned");
    body["planner"]["weights"] = json!({"foo": 1});
    let (_, _, r) = post(&c, &s.url("/v1/plan"), &body).await;
    let message = r["error"]["message"].as_str().unwrap();
    assert!(message.contains("`heading`, `velocity`, `distance`, `hysteresis`, `arrival`"), "{message}");
    // A number JSON can write but f64 cannot hold.
    let r = c
        .post(s.url("/v1/plan"))
        .header("content-type", "application/json")
        .body(r#"{"world":{},"state":{"position":[1e999,0]},"goal":{"position":[1,1]}}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 400);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["error"]["field"], "state.position.0", "{v}");
    // A position of three numbers: JSON, but the field takes two.
    let r = c
        .post(s.url("/v1/plan"))
        .header("content-type", "application/json")
        .body(r#"{"world":{},"state":{"position":[1,0,5]},"goal":{"position":[1,1]}}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 400);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["error"]["field"], "state.position", "{v}");
    assert_eq!(v["error"]["message"], "has 3 elements, more than this field takes", "{v}");
    // Not JSON at all.
    let r =
        c.post(s.url("/v1/plan")).header("content-type", "application/json").body("{not json").send().await.unwrap();
    assert_eq!(r.status(), 400);
    let v: Value = r.json().await.unwrap();
    assert!(v["error"]["message"].as_str().unwrap().contains("not valid JSON"));
    // Simulation-only caps.
    let mut sim = scenario("aligned");
    sim["max_time"] = json!(1e6);
    let (got, _, r) = post(&c, &s.url("/v1/simulate"), &sim).await;
    assert_eq!((got, r["error"]["field"].as_str()), (413, Some("max_time")));
    // The wrong method.
    assert_eq!(c.get(s.url("/v1/plan")).send().await.unwrap().status(), 405);
    // After all that, the service still plans.
    let (got, _, _) = post(&c, &s.url("/v1/plan"), &plan_request("aligned")).await;
    assert_eq!(got, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn caps_are_configurable() {
    let limits = Limits { max_obstacles: 2, ..Limits::default() };
    let config = Config { max_body_bytes: 2048, ..Config::default() };
    let s = Server::start(limits, config).await;
    let c = client();
    let (got, _, r) = post(&c, &s.url("/v1/plan"), &plan_request("aligned")).await;
    assert_eq!((got, r["error"]["field"].as_str()), (413, Some("world.obstacles")), "{r}");
    // Obstacles whose distance field would take minutes to build: refused before any work.
    let limits = Limits { field_work: 1e5, ..Limits::default() };
    let s2 = Server::start(limits, Config::default()).await;
    let mut huge = plan_request("aligned");
    huge["world"]["obstacles"] = json!([{"type": "circle", "center": [150, 100], "radius": 40}]);
    let (got, _, r) = post(&c, &s2.url("/v1/plan"), &huge).await;
    assert_eq!((got, r["error"]["field"].as_str()), (413, Some("world.obstacles")), "{r}");
    // A body over the cap: 413 with the contract's error body.
    let big = plan_request("narrow-passage");
    let (got, _, r) = post(&c, &s.url("/v1/plan"), &big).await;
    assert_eq!(got, 413, "{r}");
    assert_eq!(r["error"]["field"], "body");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_map_structure_is_cached_by_content() {
    let s = Server::default().await;
    let c = client();
    let mut req = plan_request("narrow-passage");
    for i in 0..5 {
        req["state"]["position"] = json!([i as f64, -40.0]);
        assert_eq!(post(&c, &s.url("/v1/plan"), &req).await.0, 200);
    }
    let stats = s.svc.engine.cache_stats();
    assert_eq!((stats.misses, stats.hits, stats.entries), (1, 4, 1));
    req["world"]["obstacles"][0]["radius"] = json!(2.0);
    assert_eq!(post(&c, &s.url("/v1/plan"), &req).await.0, 200);
    assert_eq!(s.svc.engine.cache_stats().misses, 2, "a different map is a different entry");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn requests_bringing_one_new_map_at_once_build_it_once() {
    let s = Server::start(Limits::default(), Config { workers: 4, queue: 4, ..Config::default() }).await;
    let c = client();
    // A large forest takes long enough to build that the four requests meet while it is built.
    let mut req = plan_request("narrow-passage");
    let trees: Vec<Value> = (0..4000).map(|k| json!({"type": "circle", "center": [(k / 64) as f64 * 7.0 - 200.0, (k % 64) as f64 * 7.0 - 220.0], "radius": 0.5})).collect();
    req["world"] = json!({"obstacles": trees, "bounds": {"min": [-220.0, -240.0], "max": [260.0, 240.0]}});
    req["state"]["position"] = json!([-215.0, -235.0]);
    let racers: Vec<_> = (0..4)
        .map(|_| {
            let (c, url, req) = (c.clone(), s.url("/v1/plan"), req.clone());
            tokio::spawn(async move { post(&c, &url, &req).await })
        })
        .collect();
    for racer in racers {
        let (status, _, body) = racer.await.unwrap();
        assert_eq!(status, 200, "{body}");
    }
    let stats = s.svc.engine.cache_stats();
    // Each miss either built the map or joined the build in progress; one build in all.
    assert_eq!(stats.misses - stats.joined, 1, "{stats:?}");
    assert_eq!(stats.misses + stats.hits, 4);
    let metrics = c.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains(&format!("hdwa_map_cache_joined_total {}", stats.joined)), "{metrics}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_pool_answers_503_with_retry_after_and_health_stays_up() {
    let config = Config { workers: 1, queue: 1, ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    let c = client();
    let body = scenario("narrow-passage");
    let url = s.url("/v1/simulate");
    let jobs: Vec<_> = (0..8)
        .map(|_| {
            let (c, url, body) = (c.clone(), url.clone(), body.clone());
            tokio::spawn(async move { post(&c, &url, &body).await })
        })
        .collect();
    // While the pool is saturated, health answers.
    let mut saw_busy = false;
    for _ in 0..200 {
        if s.svc.flights.in_flight(hybrid_dwa::server::pool::Source::Http) > 0 {
            saw_busy = true;
            let h = tokio::time::timeout(std::time::Duration::from_secs(5), c.get(s.url("/healthz")).send()).await;
            assert_eq!(h.expect("healthz must answer while every worker is busy").unwrap().status(), 200);
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    assert!(saw_busy);
    let (mut ok, mut busy) = (0, 0);
    for j in jobs {
        let (status, headers, r) = j.await.unwrap();
        match status {
            200 => ok += 1,
            503 => {
                busy += 1;
                assert_eq!(headers["retry-after"], "1");
                assert_eq!(r["error"]["code"], "overloaded");
            }
            other => panic!("unexpected {other}: {r}"),
        }
    }
    assert!(ok >= 1 && busy >= 1, "ok {ok} busy {busy}");
    let metrics = c.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains(&format!(r#"hdwa_rejected_total{{source="http"}} {busy}"#)), "{metrics}");
}

/// Does the HTTP share of the pool empty within 10 s (a cancelled flight stops at its next cycle)?
async fn drains(s: &Server) -> bool {
    for _ in 0..100 {
        if s.svc.flights.in_flight(hybrid_dwa::server::pool::Source::Http) == 0 {
            return true;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    false
}

/// A flight that takes minutes to compute: 20 km to go in steady progress (so it never stalls),
/// on a fine turn-rate grid, with the longest time budget.
fn long_flight() -> Value {
    json!({
        "planner": {"turn_rate_resolution": 0.25f64.to_radians()},
        "world": {"obstacles": []},
        "start": {"position": [0, 0], "heading": 0, "velocity": [0, 0, 0]},
        "goal": {"position": [20000, 0]},
        "max_time": 1200
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_disconnects_stops_its_simulation() {
    let s = Server::default().await;
    let body = long_flight();
    let c = reqwest::Client::builder().timeout(std::time::Duration::from_millis(1500)).build().unwrap();
    let url = s.url("/v1/simulate");
    let src = hybrid_dwa::server::pool::Source::Http;
    let svc = s.svc.clone();
    let watch = tokio::spawn(async move {
        for _ in 0..100 {
            if svc.flights.in_flight(src) > 0 {
                return true;
            }
            tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        }
        false
    });
    let sent = c.post(&url).json(&body).send().await;
    assert!(sent.is_err(), "the client should have given up first: {sent:?}");
    assert!(watch.await.unwrap(), "the simulation never started");
    assert!(drains(&s).await, "the simulation kept running after its client left");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_bearer_token_guards_the_api() {
    let config = Config { token: Some("s3cret".into()), ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    let c = client();
    let r = c.post(s.url("/v1/plan")).json(&plan_request("aligned")).send().await.unwrap();
    assert_eq!(r.status(), 401);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["error"]["code"], "unauthorized");
    let r = c.post(s.url("/v1/plan")).bearer_auth("wrong").json(&plan_request("aligned")).send().await.unwrap();
    assert_eq!(r.status(), 401);
    let r = c.post(s.url("/v1/plan")).bearer_auth("s3cret").json(&plan_request("aligned")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(c.get(s.url("/v1/scenarios")).send().await.unwrap().status(), 401);
    // Health, metrics and the page stay open.
    assert_eq!(c.get(s.url("/healthz")).send().await.unwrap().status(), 200);
    assert_eq!(c.get(s.url("/")).send().await.unwrap().status(), 200);
    assert_eq!(c.get(s.url("/metrics")).send().await.unwrap().status(), 200);
    // Unless metrics are asked to take the token as well.
    let config = Config { token: Some("s3cret".into()), metrics_need_token: true, ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    assert_eq!(c.get(s.url("/metrics")).send().await.unwrap().status(), 401);
    assert_eq!(c.get(s.url("/metrics")).bearer_auth("s3cret").send().await.unwrap().status(), 200);
    assert_eq!(c.get(s.url("/healthz")).send().await.unwrap().status(), 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cors_is_off_unless_asked_for() {
    let s = Server::default().await;
    let r = client().get(s.url("/v1/scenarios")).header("origin", "http://example.test").send().await.unwrap();
    assert!(r.headers().get("access-control-allow-origin").is_none());
    let config = Config { cors_origin: Some("http://127.0.0.1:3000".into()), ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    let r = client().get(s.url("/v1/scenarios")).header("origin", "http://127.0.0.1:3000").send().await.unwrap();
    assert_eq!(r.headers()["access-control-allow-origin"], "http://127.0.0.1:3000");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn graceful_shutdown_finishes_the_request_in_flight() {
    let mut s = Server::default().await;
    let c = client();
    let url = s.url("/v1/simulate");
    let body = scenario("narrow-passage");
    let flight = tokio::spawn({
        let c = c.clone();
        async move { post(&c, &url, &body).await }
    });
    while s.svc.flights.in_flight(hybrid_dwa::server::pool::Source::Http) == 0 {
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    s.shutdown();
    let (status, _, r) = flight.await.unwrap();
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached");
    s.task.take().unwrap().await.unwrap().unwrap();
    assert!(c.get(s.url("/healthz")).send().await.is_err(), "no longer accepting");
}

/// The real binary: `hdwa serve` on port 0, a request in flight, SIGTERM, exit status 0.
#[test]
fn the_binary_exits_zero_on_sigterm_after_finishing_its_work() {
    let (mut child, base) = crate::common::spawn_hdwa(&["serve", "--http", "127.0.0.1:0", "--no-zenoh"]);
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build().unwrap();
    rt.block_on(async {
        let c = client();
        let url = format!("{base}/v1/simulate");
        // About a second of work: long enough to be in flight when the signal comes.
        let mut body = long_flight();
        body["max_time"] = json!(30);
        let flight = tokio::spawn(async move { post(&c, &url, &body).await });
        // Wait until the flight is being planned, as the service itself reports it.
        let metrics = format!("{base}/metrics");
        for _ in 0..500 {
            let m = client().get(&metrics).send().await.unwrap().text().await.unwrap();
            if m.contains(r#"hdwa_in_flight{source="http"} 1"#) {
                break;
            }
            tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        }
        let killed = std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
        assert!(killed.success());
        let (status, _, r) = flight.await.unwrap();
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["outcome"], "timeout", "the whole 30 s were flown");
    });
    let exit = child.wait().unwrap();
    assert!(exit.success(), "exit status {exit:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_request_past_the_deadline_gets_504_and_its_work_stops() {
    let config = Config { deadline: std::time::Duration::from_millis(300), ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    let body = long_flight();
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &body).await;
    assert_eq!(status, 504, "{r}");
    assert_eq!(r["error"]["code"], "timeout");
    assert!(drains(&s).await, "the simulation kept running past its deadline");
}

/// The service serves its own contract, open like the page (the spec holds no secret), byte for byte
/// the file in the repository.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_service_serves_its_own_spec() {
    let config = Config { token: Some("s3cret".into()), ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    let r = client().get(s.url("/openapi.yaml")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/yaml");
    let text = r.text().await.unwrap();
    let file = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/api/openapi.yaml")).unwrap();
    assert!(text == file, "the served spec differs from api/openapi.yaml");
    let spec: Value = serde_yaml::from_str(&text).unwrap();
    assert!(spec["paths"]["/v1/plan"]["post"].is_object(), "{}", spec["paths"]);
    let metrics = client().get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains(r#"hdwa_requests_total{route="/openapi.yaml",status="200"} 1"#), "{metrics}");
}

/// `hdwa_plan_seconds` counts plans computed, not requests refused: neither those refused before
/// the work (not JSON) nor those the job itself refuses (invalid, over a cap).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_computed_plans_are_counted_in_the_plan_histogram() {
    let s = Server::default().await;
    let c = client();
    let refused = [
        (400, "start inside an obstacle", {
            let mut v = plan_request("aligned");
            v["state"]["position"] = json!([150, 2]);
            v
        }),
        (413, "candidates over the cap", {
            let mut v = plan_request("aligned");
            v["planner"]["turn_rate_resolution"] = json!(1e-5);
            v
        }),
        (400, "negative stamp", {
            let mut v = plan_request("aligned");
            v["stamp"] = json!(-1);
            v
        }),
    ];
    for (status, what, body) in &refused {
        let (got, _, r) = post(&c, &s.url("/v1/plan"), body).await;
        assert_eq!(got, *status, "{what}: {r}");
    }
    let r = c
        .post(s.url("/v1/plan"))
        .header("content-type", "text/plain")
        .body(plan_request("aligned").to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 415);
    let mut sim = scenario("aligned");
    sim["start"]["position"] = json!([150, 2]);
    assert_eq!(post(&c, &s.url("/v1/simulate"), &sim).await.0, 400);
    let metrics = c.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(!metrics.contains("hdwa_plan_seconds_count"), "refused requests counted:\n{metrics}");

    let (got, _, r) = post(&c, &s.url("/v1/plan"), &plan_request("aligned")).await;
    assert_eq!(got, 200, "{r}");
    let metrics = c.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains(r#"hdwa_plan_seconds_count{route="/v1/plan"} 1"#), "{metrics}");
    assert!(!metrics.contains(r#"hdwa_plan_seconds_count{route="/v1/simulate"}"#), "{metrics}");
    let help = metrics.lines().find(|l| l.starts_with("# HELP hdwa_plan_seconds ")).unwrap();
    assert!(help.contains("computed") && help.contains("refused"), "{help}");
}

/// Replies give times as the decimals they are (46 steps of 0.2 s is 9.2 s, not 9.200000000000001),
/// and a goal inside an obstacle is refused naming the obstacle.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn times_carry_no_float_noise_and_a_blocked_goal_names_its_obstacle() {
    let server = Server::default().await;
    let client = reqwest::Client::new();
    let mut body = scenario("narrow-passage");
    body["max_time"] = json!(10.0);
    let (status, _, reply) = post(&client, &server.url("/v1/simulate"), &body).await;
    assert_eq!(status, 200, "{reply}");
    for p in reply["trajectory"].as_array().unwrap() {
        let t = p["t"].as_f64().unwrap();
        assert!(t.to_string().len() <= 5, "t = {t} carries float noise");
    }
    let mut body = plan_request("aligned");
    let obstacles = body["world"]["obstacles"].as_array().unwrap().clone();
    let (i, centre) = obstacles
        .iter()
        .enumerate()
        .find_map(|(i, o)| (o["type"] == "circle").then(|| (i, o["center"].clone())))
        .expect("the aligned scenario has a circle");
    body["goal"]["position"] = centre;
    let (status, _, reply) = post(&client, &server.url("/v1/plan"), &body).await;
    assert_eq!(status, 400, "{reply}");
    assert_eq!(reply["error"]["field"], "goal.position");
    let message = reply["error"]["message"].as_str().unwrap();
    assert!(message.contains(&format!("obstacle {i} (circle)")), "{message}");
}
