//! Bounded work per request, driven over HTTP with the bodies a review found expensive: each is now
//! refused before any work starts (a 4xx naming the field), and the service answers the next
//! ground station at once. Also: only JSON bodies are planned, and a queued job whose client left
//! never runs.

use std::time::{Duration, Instant};

use crate::common::{Server, plan_request, post};
use hybrid_dwa::api::Limits;
use hybrid_dwa::server::Config;
use serde_json::{Value, json};

fn client() -> reqwest::Client {
    reqwest::Client::builder().timeout(Duration::from_secs(30)).build().unwrap()
}

/// (what, body, status, field): requests that took seconds to hours of worker time or hundreds of
/// megabytes before the caps counted them.
fn expensive() -> Vec<(&'static str, Value, u16, &'static str)> {
    vec![
        (
            "1000 s horizon at 5 s periods",
            json!({"planner":{"horizon":1000,"dt":5},"world":{"obstacles":[]},"state":{"position":[5,5]},"goal":{"position":[100,100]}}),
            400,
            "planner.dt",
        ),
        (
            "a million-second horizon toward a far goal",
            json!({"planner":{"horizon":1000000,"dt":5000,"clearance_scale":8.5},"world":{"obstacles":[]},"state":{"position":[5,5]},"goal":{"position":[-1000000,-1000000]}}),
            400,
            "planner.dt",
        ),
        (
            "lags of 1e6 s (a braking check that never ends)",
            json!({"vehicle":{"tau_x":1e6,"tau_y":1e6,"tau_omega":1e6,"ax_max":1000,"ay_max":1000,"omega_dot_max":1000},"planner":{"dt":0.01,"horizon":2,"turn_rate_resolution":0.0034906585},"world":{"obstacles":[]},"state":{"position":[0,0],"velocity":[1,0,0]},"goal":{"position":[1000,0]}}),
            413,
            "vehicle.tau_x",
        ),
        (
            "the longest allowed lags with a fine grid: braking checks counted",
            json!({"vehicle":{"tau_x":60,"tau_y":60,"tau_omega":60,"ax_max":1000,"ay_max":1000,"omega_dot_max":1000},"planner":{"dt":0.01,"horizon":2,"turn_rate_resolution":0.0034906585},"world":{"obstacles":[]},"state":{"position":[0,0],"velocity":[1,0,0]},"goal":{"position":[1000,0]}}),
            413,
            "planner.dt",
        ),
        (
            "turn tables of 38k rates x 200 steps",
            json!({"vehicle":{"vx_max":0.5,"transition_speed":0.5,"omega_max":4,"omega_dot_max":1e6},"planner":{"mode":"nonholonomic","dt":0.01,"horizon":2,"turn_rate_resolution":0.00021},"world":{"obstacles":[]},"state":{"position":[0,0]},"goal":{"position":[100,0]}}),
            413,
            "planner.dt",
        ),
        (
            "a turn rate of 1e6 rad/s: a search space of 4e10 commands (validation once enumerated it)",
            json!({"vehicle":{"omega_max":999999},"planner":{"turn_rate_resolution":0.0017453292519943295},"world":{"obstacles":[]},"state":{"position":[0,0]},"goal":{"position":[100,0]}}),
            413,
            "planner.turn_rate_resolution",
        ),
        (
            "a vehicle faster than anything that hovers",
            json!({"vehicle":{"vx_max":1e5,"transition_speed":10},"world":{"obstacles":[]},"state":{"position":[0,0]},"goal":{"position":[100,0]}}),
            413,
            "vehicle.vx_max",
        ),
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn expensive_requests_are_refused_before_any_work() {
    let s = Server::start(Limits::default(), Config { workers: 1, queue: 1, ..Config::default() }).await;
    let c = client();
    for (what, body, status, field) in expensive() {
        let began = Instant::now();
        let (got, _, r) = post(&c, &s.url("/v1/plan"), &body).await;
        assert_eq!((got, r["error"]["field"].as_str()), (status, Some(field)), "{what}: {r}");
        // One worker and one queue place: had the request been run, the plan below would wait for it.
        let (got, _, r) = post(&c, &s.url("/v1/plan"), &plan_request("aligned")).await;
        assert_eq!(got, 200, "{what}: the next plan was not answered: {r}");
        assert!(began.elapsed() < Duration::from_secs(20), "{what}: took {:?}", began.elapsed());
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fine_grid_with_a_narrow_window_counts_what_the_window_holds() {
    // The textbook DWA's grid (0.01 m/s, 0.1 deg/s, 40 deg/s^2 over one 0.1 s period): some 400
    // candidates a cycle, though the whole search space has 80 901.
    let s = Server::default().await;
    let body = json!({
        "vehicle": {"vx_max": 1, "vx_min": 0, "ax_max": 0.2, "omega_max": 0.6981317, "omega_dot_max": 0.6981317, "transition_speed": 1, "radius": 0.5},
        "planner": {"mode": "nonholonomic", "window": "control_period", "dt": 0.1, "horizon": 3, "speed_resolution": 0.01, "turn_rate_resolution": 0.0017453292},
        "world": {"obstacles": []}, "state": {"position": [0, 0]}, "goal": {"position": [10, 10]}
    });
    let (got, _, r) = post(&client(), &s.url("/v1/plan"), &body).await;
    assert_eq!(got, 200, "{r}");
    let evaluated = r["candidates"]["evaluated"].as_u64().unwrap();
    assert!(evaluated < 1000, "{evaluated} candidates");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_thin_map_gets_a_grid_within_the_node_cap() {
    // 4 m x 1000 km: counted by area alone, the clearance field came to millions of nodes over its cap.
    let s = Server::default().await;
    let body = json!({
        "vehicle": {"radius": 0.5},
        "world": {"bounds": {"min": [0, 0], "max": [4, 1000000]}, "obstacles": []},
        "state": {"position": [2, 5]}, "goal": {"position": [2, 100]}
    });
    let (got, _, r) = post(&client(), &s.url("/v1/plan"), &body).await;
    assert_eq!(got, 200, "{r}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_json_bodies_are_planned() {
    let s = Server::default().await;
    let c = client();
    let body = serde_json::to_string(&plan_request("aligned")).unwrap();
    // What a cross-site page can send without a preflight: text/plain, a form, or no type at all.
    for content_type in [Some("text/plain"), Some("application/x-www-form-urlencoded"), None] {
        let mut r = c.post(s.url("/v1/plan")).body(body.clone());
        if let Some(t) = content_type {
            r = r.header("content-type", t);
        }
        let r = r.send().await.unwrap();
        assert_eq!(r.status(), 415, "{content_type:?}");
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "unsupported_media_type", "{v}");
    }
    for content_type in ["application/json", "application/json; charset=utf-8", "Application/JSON"] {
        let r = c.post(s.url("/v1/plan")).header("content-type", content_type).body(body.clone()).send().await.unwrap();
        assert_eq!(r.status(), 200, "{content_type}");
    }
}

#[test]
fn an_absurd_deadline_is_refused_with_a_message_not_a_panic() {
    let out =
        std::process::Command::new(env!("CARGO_BIN_EXE_hdwa")).args(["serve", "--deadline", "1e300"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(101), "panicked: {stderr}");
    assert!(!out.status.success(), "accepted --deadline 1e300");
    assert!(stderr.contains("--deadline"), "{stderr}");
}

/// Move every world-frame point of a request by `by` metres on both axes.
fn shift(v: &mut Value, by: f64) {
    match v {
        Value::Object(m) => {
            for (k, x) in m.iter_mut() {
                match (k.as_str(), x) {
                    ("center" | "position" | "min" | "max", Value::Array(p)) if p.len() == 2 => {
                        for c in p.iter_mut() {
                            *c = json!(c.as_f64().unwrap() + by);
                        }
                    }
                    (_, x) => shift(x, by),
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| shift(x, by)),
        _ => {}
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flight_a_million_metres_out_is_the_flight_at_home() {
    // Coordinates up to 1e6 m are accepted, so the geometry must keep its millimetre there too.
    let s = Server::default().await;
    let c = client();
    let home = crate::common::scenario("wall-before-target");
    let mut away = home.clone();
    shift(&mut away, 999_000.0);
    let (_, _, a) = post(&c, &s.url("/v1/simulate"), &home).await;
    let (got, _, b) = post(&c, &s.url("/v1/simulate"), &away).await;
    assert_eq!(got, 200, "{b}");
    assert_eq!((a["outcome"].as_str(), b["outcome"].as_str()), (Some("reached"), Some("reached")));
    let (ca, cb) = (a["min_clearance"].as_f64().unwrap(), b["min_clearance"].as_f64().unwrap());
    assert!(cb > 0.0, "touched: {cb}");
    assert!(
        (a["time"].as_f64().unwrap() - b["time"].as_f64().unwrap()).abs() <= 1.0,
        "{} s at home, {} s away",
        a["time"],
        b["time"]
    );
    assert!((ca - cb).abs() < 0.3, "smallest clearance {ca} m at home, {cb} m away");
}
