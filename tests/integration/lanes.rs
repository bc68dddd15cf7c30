//! A control loop's plan answers within its cycle whatever else runs: plans have threads of their
//! own (the plan lane) and never queue behind whole flights; a plan that could not start within its
//! deadline is refused, not answered late; every answer says which state it answers and when it
//! was computed.

use std::time::Duration;

use crate::common::{Server, plan_request, post};
use hybrid_dwa::api::Limits;
use hybrid_dwa::server::Config;
use hybrid_dwa::server::pool::Source;
use serde_json::{Value, json};

/// A flight that takes minutes to compute (see tests/integration/http.rs): 20 km on a fine turn-rate grid.
fn long_flight() -> Value {
    json!({
        "planner": {"turn_rate_resolution": 0.25f64.to_radians()},
        "world": {"obstacles": []},
        "start": {"position": [0, 0]},
        "goal": {"position": [20000, 0]},
        "max_time": 1200
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_does_not_wait_behind_flights_and_says_what_it_answers() {
    // One thread and one queue place per lane: two flights fill the flight lane.
    let config = Config { workers: 1, queue: 1, source_share: 1.0, ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    let c = reqwest::Client::builder().timeout(Duration::from_secs(3)).build().unwrap();
    // One after the other: the second queues once the first holds the thread.
    let started = |n: usize| {
        s.svc
            .metrics
            .render([&s.svc.plans, &s.svc.flights], s.svc.engine.cache_stats())
            .contains(&format!(r#"hdwa_queue_wait_seconds_count{{lane="flight"}} {n}"#))
    };
    let mut flights = Vec::new();
    for n in 1..=2 {
        let (c, url) = (c.clone(), s.url("/v1/simulate"));
        flights.push(tokio::spawn(async move { c.post(url).json(&long_flight()).send().await }));
        for _ in 0..300 {
            if s.svc.flights.in_flight(Source::Http) == n && (n == 2 || started(1)) {
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }
    if s.svc.flights.in_flight(Source::Http) != 2 {
        let first = flights.into_iter().next().unwrap();
        panic!("the flights do not both hold the flight lane: {:?}", first.await.unwrap().map(|r| r.status()));
    }
    // A third flight is refused at once: that lane is full.
    let (status, _, _) = post(&c, &s.url("/v1/simulate"), &long_flight()).await;
    assert_eq!(status, 503);
    // Plans still answer, one after another, each stamped.
    let mut body = plan_request("narrow-passage");
    for k in 0..5 {
        body["stamp"] = json!(1_800_000_000.0 + k as f64 * 0.2);
        let (status, _, r) = post(&c, &s.url("/v1/plan"), &body).await;
        assert_eq!(status, 200, "plan {k} behind two flights: {r}");
        assert_eq!(r["stamp"], body["stamp"], "the reply names the state it answers");
        let queued = r["queued"].as_f64().unwrap();
        assert!(queued < 0.6, "plan {k} waited {queued} s: past its default deadline it would have been refused");
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64();
        let computed = r["computed_at"].as_f64().unwrap();
        assert!(computed <= now && computed > now - 10.0, "computed at {computed}, now {now}");
    }
    assert_eq!(s.svc.flights.in_flight(Source::Http), 2, "the flights were still running all along");
    // Queue waits are counted per lane.
    let metrics = c.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains(r#"hdwa_queue_wait_seconds_count{lane="plan"} 5"#), "{metrics}");
    assert!(
        metrics.contains(r#"hdwa_queue_wait_seconds_count{lane="flight"} 1"#),
        "the second flight still queues: {metrics}"
    );
    for f in flights {
        f.abort();
    }
}

/// A plan that waited for a thread longer than its deadline is answered 504 naming `deadline`:
/// the state it was sent for is stale by then.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_that_cannot_start_within_its_deadline_is_refused_not_answered_late() {
    let config = Config { workers: 1, queue: 2, source_share: 1.0, ..Config::default() };
    let s = Server::start(Limits::default(), config).await;
    let c = reqwest::Client::new();
    // A plan on a large new costmap holds the one plan thread for a while (its map is built first).
    let mut slow = plan_request("aligned");
    let (w, h) = (1500usize, 1500usize);
    let data: Vec<i64> = (0..w * h).map(|k| if k % 97 == 0 && (k / w) % 2 == 0 { 100 } else { 0 }).collect();
    slow["world"]["obstacles"] = json!([{"type": "occupancy_grid", "origin": [300, 300], "resolution": 0.12, "width": w, "height": h, "data": data}]);
    slow["world"].as_object_mut().unwrap().remove("bounds");
    let slow_job = {
        let (c, url) = (c.clone(), s.url("/v1/plan"));
        tokio::spawn(async move { post(&c, &url, &slow).await })
    };
    // Until it has left the queue for the thread (its body is read and parsed first).
    let started = || {
        s.svc
            .metrics
            .render([&s.svc.plans, &s.svc.flights], s.svc.engine.cache_stats())
            .contains(r#"hdwa_queue_wait_seconds_count{lane="plan"} 1"#)
    };
    for _ in 0..1000 {
        if started() {
            break;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    assert!(started(), "the slow plan never started");
    let mut quick = plan_request("aligned");
    quick["deadline"] = json!(0.01);
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &quick).await;
    assert_eq!((status, r["error"]["field"].as_str()), (504, Some("deadline")), "{r}");
    let (status, _, r) = slow_job.await.unwrap();
    assert_eq!(status, 200, "{r}");
    // Bad deadlines and stamps are refused by name.
    for (field, value) in
        [("deadline", json!(0)), ("deadline", json!(0.005)), ("deadline", json!(1e6)), ("stamp", json!(-1))]
    {
        let mut body = plan_request("aligned");
        body[field] = value;
        let (status, _, r) = post(&c, &s.url("/v1/plan"), &body).await;
        assert_eq!((status, r["error"]["field"].as_str()), (400, Some(field)), "{r}");
    }
}
