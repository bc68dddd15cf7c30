//! A fleet in one request (POST /v1/fleet, and the zenoh `fleet` queryable): vehicles flown side by
//! side, each avoiding the others; the standard encounters of multi-agent avoidance (head-on, the
//! antipodal swap of N vehicles on a circle, a crossing) flown over HTTP, and bad fleets named.

use crate::common::zenoh::{ask, client, free_port, instance, querier};
use crate::common::{Server, post};
use serde_json::{Value, json};
use std::time::Duration;

use hybrid_dwa::server::Config;

fn client_http() -> reqwest::Client {
    reqwest::Client::new()
}

/// `n` hybrid vehicles on a circle of `radius` m about the origin, each bound for the opposite point.
fn antipodal(n: usize, radius: f64) -> Value {
    let vehicles: Vec<Value> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let (x, y) = (radius * a.cos(), radius * a.sin());
            // Facing the centre: heading is measured from north (x), clockwise (towards y).
            let heading = (-y).atan2(-x);
            json!({"start": {"position": [x, y], "heading": heading}, "goal": {"position": [-x, -y]}, "planner": {"mode": "hybrid"}})
        })
        .collect();
    json!({"world": {"obstacles": []}, "vehicles": vehicles, "max_time": 120})
}

fn assert_all_arrive(what: &str, r: &Value) {
    for (i, v) in r["vehicles"].as_array().unwrap().iter().enumerate() {
        assert_eq!(v["outcome"], "reached", "{what}: vehicle {i}: {} at t = {}", v["outcome"], v["time"]);
    }
    let closest = r["closest_approach"]["distance"].as_f64().unwrap();
    assert!(closest > 0.0, "{what}: two footprints touched: {}", r["closest_approach"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn head_on_both_give_way_and_arrive() {
    let s = Server::default().await;
    for mode in ["nonholonomic", "hybrid"] {
        let body = json!({"world": {"obstacles": []}, "vehicles": [
            {"start": {"position": [0, 0], "heading": 0}, "goal": {"position": [250, 0]}, "planner": {"mode": mode}},
            {"start": {"position": [250, 0], "heading": std::f64::consts::PI}, "goal": {"position": [0, 0]}, "planner": {"mode": mode}},
        ]});
        let (status, _, r) = post(&client_http(), &s.url("/v1/fleet"), &body).await;
        assert_eq!(status, 200, "{r}");
        assert_all_arrive(&format!("head-on, {mode}"), &r);
        // They did meet: the closest approach came mid-way, not at the start.
        let t = r["closest_approach"]["t"].as_f64().unwrap();
        assert!(t > 2.0, "{mode}: closest at t = {t}");
    }
}

/// A server whose deadline a swap of eight hybrid vehicles fits in: about a minute of planning on
/// this project's 2-core machines with other tests running, past the default 60 s (docs/reproduction.md, "Fleets").
async fn patient_server() -> Server {
    Server::start(Default::default(), Config { deadline: Duration::from_secs(600), ..Config::default() }).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_antipodal_swap_of_two_four_and_eight() {
    let s = patient_server().await;
    for n in [2, 4, 8] {
        let (status, _, r) = post(&client_http(), &s.url("/v1/fleet"), &antipodal(n, 120.0)).await;
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["vehicles"].as_array().unwrap().len(), n);
        assert_all_arrive(&format!("swap of {n}"), &r);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fleet_of_one_is_a_simulation() {
    let s = Server::default().await;
    let one = json!({"world": {"obstacles": [{"type": "circle", "center": [60, 2], "radius": 5}]},
                     "start": {"position": [0, 0]}, "goal": {"position": [150, 0]}});
    let (_, _, alone) = post(&client_http(), &s.url("/v1/simulate"), &one).await;
    let fleet = json!({"world": one["world"], "vehicles": [{"start": one["start"], "goal": one["goal"]}]});
    let (status, _, r) = post(&client_http(), &s.url("/v1/fleet"), &fleet).await;
    assert_eq!(status, 200, "{r}");
    assert!(r.get("closest_approach").is_none(), "{r}");
    let flown = &r["vehicles"][0];
    assert_eq!(flown["outcome"], alone["outcome"]);
    assert_eq!(flown["trajectory"].as_array().unwrap().len(), alone["trajectory"].as_array().unwrap().len());
    for (a, b) in flown["trajectory"].as_array().unwrap().iter().zip(alone["trajectory"].as_array().unwrap()) {
        assert_eq!((&a["position"], &a["command"]), (&b["position"], &b["command"]));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_fleets_get_a_4xx_naming_the_field() {
    let s = Server::default().await;
    let base = antipodal(2, 50.0);
    let with = |f: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        f(&mut v);
        v
    };
    let cases = [
        (with(&|v| v["vehicles"] = json!([])), 400, "vehicles"),
        (with(&|v| v["vehicles"][1]["vehicle"] = json!({"radius": -1})), 400, "vehicles.1.vehicle.radius"),
        (with(&|v| v["vehicles"][1]["planner"]["dt"] = json!(0.1)), 400, "vehicles.1.planner.dt"),
        (with(&|v| v["vehicles"][1]["start"]["position"] = json!([49, 0.5])), 400, "vehicles.1.start.position"),
        (with(&|v| v["vehicles"][0]["goal"]["position"] = json!([1e300, 0])), 400, "vehicles.0.goal.position.0"),
        (with(&|v| v["vehicles"][0]["colour"] = json!("red")), 400, "vehicles.0.colour"),
        (
            with(&|v| v["world"]["obstacles"] = json!([{"type": "circle", "center": [0, 0], "radius": -2}])),
            400,
            "world.obstacles.0.radius",
        ),
        (with(&|v| v["vehicles"] = json!(vec![base["vehicles"][0].clone(); 17])), 413, "vehicles"),
    ];
    for (body, status, field) in cases {
        let (got, _, r) = post(&client_http(), &s.url("/v1/fleet"), &body).await;
        assert_eq!((got, r["error"]["field"].as_str()), (status, Some(field)), "{r}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_fleet_queryable_answers_what_http_answers() {
    let port = free_port();
    let (svc, t) = instance("f1", "only", port, &[]).await;
    let s = Server::start(Default::default(), Default::default()).await;
    drop(svc);
    // Four vehicles on a small circle: a few seconds of planning, inside the query's timeout.
    let body = antipodal(4, 40.0);
    let (_, _, over_http) = post(&client_http(), &s.url("/v1/fleet"), &body).await;
    let c = client(&[port]).await;
    let reply = ask(&querier(&c, "f1/fleet").await, body.to_string()).await.expect("the fleet flies");
    let over_zenoh: Value = serde_json::from_str(&reply).unwrap();
    let strip = |mut v: Value| {
        for f in v["vehicles"].as_array_mut().unwrap() {
            f["stats"].as_object_mut().unwrap().remove("plan_time_us");
        }
        v
    };
    assert_eq!(strip(over_zenoh), strip(over_http));
    t.close().await;
}
