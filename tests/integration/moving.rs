//! Moving obstacles over HTTP, as a ground station would send them: an obstacle with a `velocity`
//! moves at it from t = 0, the planner avoids it where it will be, and the simulator referees every
//! flown segment against where it truly is (`struck` when it runs down a vehicle that could not flee).

use crate::common::{Server, post};
use serde_json::{Value, json};

fn client() -> reqwest::Client {
    reqwest::Client::new()
}

/// A 5 m circle crossing the straight line from start to goal, timed to meet a vehicle that flies
/// straight at full speed: it passes (150, 0) at t = 10 s, when such a vehicle would be there.
fn crossing(mode: &str) -> Value {
    json!({
        "world": {"obstacles": [{"type": "circle", "center": [150, 150], "radius": 5, "velocity": [0, -15]}]},
        "start": {"position": [0, 0]},
        "goal": {"position": [300, 0]},
        "planner": {"mode": mode},
    })
}

/// A 1 m obstacle at 40 m/s (faster than the vehicle can fly) down a 5 m wide corridor at a vehicle
/// at rest: nothing the vehicle does can keep it clear.
fn run_down(mode: &str) -> Value {
    json!({
        "world": {"obstacles": [
            {"type": "rectangle", "center": [0, 4], "size": [400, 3]},
            {"type": "rectangle", "center": [0, -4], "size": [400, 3]},
            {"type": "circle", "center": [80, 0], "radius": 1, "velocity": [-40, 0]},
        ]},
        "start": {"position": [0, 0]},
        "goal": {"position": [-150, 0]},
        "planner": {"mode": mode},
        "max_time": 30,
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_crossing_obstacle_is_avoided_where_it_will_be() {
    let s = Server::default().await;
    for mode in ["holonomic", "nonholonomic", "hybrid"] {
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &crossing(mode)).await;
        assert_eq!(status, 200, "{mode}: {r}");
        assert_eq!(r["outcome"], "reached", "{mode}: {}", r["outcome"]);
        // min_clearance counts the moving obstacle where it was at each instant.
        let clearance = r["min_clearance"].as_f64().unwrap();
        assert!(clearance > 0.0 && clearance < 150.0, "{mode}: {clearance}");
        // Without its velocity the circle stands far off the line: the flight would be straight and
        // quicker. With it, the flight is not the same one (the planner saw it coming).
        let mut still = crossing(mode);
        still["world"]["obstacles"][0].as_object_mut().unwrap().remove("velocity");
        let (_, _, free) = post(&client(), &s.url("/v1/simulate"), &still).await;
        assert_eq!(free["outcome"], "reached");
        assert_ne!(free["trajectory"], r["trajectory"], "{mode}: the moving obstacle changed nothing");
    }
}

/// A 5 m circle at 8 m/s coming straight at a vehicle at rest in open air, 40 m off, between it and
/// its target: every way on braked to rest in the circle's path, so waiting at rest was the only
/// admissible choice, and the vehicle was run down in 4.2-4.4 s in every mode. A way to rest must
/// now keep off the circle's predicted path for the horizon after it, so there is none: the vehicle
/// evades.
fn oncoming(mode: &str) -> Value {
    json!({
        "world": {"obstacles": [{"type": "circle", "center": [0, 40], "radius": 5, "velocity": [0, -8]}]},
        "start": {"position": [0, 0]},
        "goal": {"position": [0, 150]},
        "planner": {"mode": mode},
        "max_time": 60,
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_vehicle_in_the_way_of_something_slower_gets_out_of_its_way() {
    let s = Server::default().await;
    for mode in ["holonomic", "nonholonomic", "hybrid"] {
        // The first cycle already says so on the wire.
        let mut plan = oncoming(mode);
        let start = plan.as_object_mut().unwrap().remove("start").unwrap();
        plan["state"] = start;
        plan.as_object_mut().unwrap().remove("max_time");
        let (status, _, r) = post(&client(), &s.url("/v1/plan"), &plan).await;
        assert_eq!(status, 200, "{mode}: {r}");
        assert_eq!(r["status"], "evading", "{mode}: {r}");
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &oncoming(mode)).await;
        assert_eq!(status, 200, "{mode}: {r}");
        assert!(r["min_clearance"].as_f64().unwrap() > 0.0, "{mode}: {} ({})", r["min_clearance"], r["outcome"]);
        // The holonomic vehicle holds its heading: fled north, past its target's latitude, it can
        // no longer fly toward it (it never flies backward) and stalls, untouched.
        if mode != "holonomic" {
            assert_eq!(r["outcome"], "reached", "{mode}: {}", r["outcome"]);
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_vehicle_run_down_by_something_faster_is_struck_not_collided() {
    let s = Server::default().await;
    for mode in ["holonomic", "nonholonomic", "hybrid"] {
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &run_down(mode)).await;
        assert_eq!(status, 200, "{mode}: {r}");
        assert_eq!(r["outcome"], "struck", "{mode}: {}", r["outcome"]);
        assert!(r["min_clearance"].as_f64().unwrap() <= 0.0);
        // Struck before it could get far: the obstacle covers the 80 m in 2 s.
        assert!(r["time"].as_f64().unwrap() < 4.0, "{mode}: {}", r["time"]);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_sees_an_obstacle_coming() {
    let s = Server::default().await;
    // Hovering, the goal straight ahead, and an obstacle about to cross just ahead: the plan that
    // knows it differs from the one that sees the obstacle standing where it is now.
    let plan = |velocity: Option<[f64; 2]>| {
        let mut o = json!({"type": "circle", "center": [25, 30], "radius": 3});
        if let Some(v) = velocity {
            o["velocity"] = json!(v);
        }
        json!({"world": {"obstacles": [o]}, "state": {"position": [0, 0], "velocity": [10, 0, 0]},
               "goal": {"position": [200, 0]}, "planner": {"mode": "hybrid"}})
    };
    let (status, _, moving) = post(&client(), &s.url("/v1/plan"), &plan(Some([0.0, -15.0]))).await;
    assert_eq!(status, 200, "{moving}");
    assert_eq!(moving["status"], "ok");
    let (_, _, still) = post(&client(), &s.url("/v1/plan"), &plan(None)).await;
    assert_eq!(still["status"], "ok");
    assert_ne!(moving["command"], still["command"], "the crossing obstacle changed nothing: {moving}");
    // The first control period, the one that will be flown, keeps clear of where the obstacle is then.
    let radius = hybrid_dwa::vehicle::Vehicle::default().radius;
    let first = &moving["predicted"][0];
    let t = first["t"].as_f64().unwrap();
    let (x, y) = (first["position"][0].as_f64().unwrap(), first["position"][1].as_f64().unwrap());
    assert!((x - 25.0).hypot(y - (30.0 - 15.0 * t)) - 3.0 > radius, "{first}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_velocities_get_a_4xx_naming_the_field() {
    let s = Server::default().await;
    let with = |o: Value| {
        json!({"world": {"obstacles": [{"type": "circle", "center": [50, 50], "radius": 1}, o]},
               "state": {"position": [0, 0]}, "goal": {"position": [100, 0]}})
    };
    let cases = [
        (
            json!({"type": "circle", "center": [80, 0], "radius": 1, "velocity": [0, "x"]}),
            400,
            "world.obstacles.1.velocity.1",
        ),
        (
            json!({"type": "circle", "center": [80, 0], "radius": 1, "velocity": null}),
            400,
            "world.obstacles.1.velocity",
        ),
        (
            json!({"type": "circle", "center": [80, 0], "radius": 1, "velocity": [0, 300]}),
            400,
            "world.obstacles.1.velocity",
        ),
        (
            json!({"type": "rectangle", "center": [80, 0], "size": [2, 2], "velocity": [1e300, 1e300]}),
            400,
            "world.obstacles.1.velocity.0",
        ),
        // Where it is at t = 0 it covers the vehicle.
        (json!({"type": "circle", "center": [1, 0], "radius": 1, "velocity": [5, 0]}), 400, "state.position"),
        (
            json!({"type": "circle", "center": [80, 0], "radius": 1, "velocity": [0, 1], "speed": 3}),
            400,
            "world.obstacles.1.speed",
        ),
    ];
    for (o, status, field) in cases {
        let (got, _, r) = post(&client(), &s.url("/v1/plan"), &with(o.clone())).await;
        assert_eq!((got, r["error"]["field"].as_str()), (status, Some(field)), "{o}: {r}");
    }
    // More moving obstacles than the cap: refused before any work.
    let many: Vec<Value> = (0..40)
        .map(|i| json!({"type": "circle", "center": [100 + 10 * i, 50], "radius": 1, "velocity": [0, 1]}))
        .collect();
    let body = json!({"world": {"obstacles": many}, "state": {"position": [0, 0]}, "goal": {"position": [100, 0]}});
    let (got, _, r) = post(&client(), &s.url("/v1/plan"), &body).await;
    assert_eq!((got, r["error"]["field"].as_str()), (413, Some("world.obstacles")), "{r}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn seeded_encounters_never_drive_into_anything() {
    // The suite's encounters family (`hdwa suite --family encounters`), a few maps in every mode,
    // over HTTP: no contact with a still obstacle, none driven into; `struck` is the only contact.
    let s = Server::default().await;
    for index in 0..6 {
        let scenario = hybrid_dwa::suite::generate(hybrid_dwa::suite::Family::Encounters, 5, index);
        for mode in ["holonomic", "nonholonomic", "hybrid"] {
            let mut body = serde_json::to_value(&scenario.request).unwrap();
            body["planner"]["mode"] = json!(mode);
            let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &body).await;
            assert_eq!(status, 200, "{}: {r}", scenario.name);
            assert_ne!(r["outcome"], "collided", "{} {mode}", scenario.name);
            if r["outcome"] != "struck" {
                assert!(r["min_clearance"].as_f64().unwrap() > 0.0, "{} {mode}: {}", scenario.name, r["min_clearance"]);
            }
        }
    }
}
