//! The zenoh transport, hermetic: peers on 127.0.0.1 with explicit endpoints, multicast scouting off,
//! the service in-process. Every wait is bounded, so a failure fails instead of hanging.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::common::zenoh::*;

use hybrid_dwa::api::{Engine, SimulateRequest, StateSpec};
use hybrid_dwa::server::Service;
use hybrid_dwa::server::zenoh::shard;
use serde_json::{Value, json};
use zenoh::Session;

/// An in-process HTTP server over the same service.
async fn http(svc: Arc<Service>) -> String {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, hybrid_dwa::server::http::router(svc)).await.unwrap() });
    format!("http://{addr}")
}

fn aligned() -> SimulateRequest {
    hybrid_dwa::scenarios::by_name("aligned").unwrap().request
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queryables_answer_exactly_what_http_answers() {
    let port = free_port();
    let (svc, t) = instance("t1", "only", port, &[]).await;
    let base = http(svc.clone()).await;
    let web = reqwest::Client::new();
    let c = client(&[port]).await;

    let mut plan = aligned().plan_at_start();
    plan.evaluation = true;
    let body = serde_json::to_string(&plan).unwrap();
    let over_http = web
        .post(format!("{base}/v1/plan"))
        .header("content-type", "application/json")
        .body(body.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(over_http.status(), 200);
    let over_http = over_http.text().await.unwrap();
    for key in ["t1/plan", "t1/instance/only/plan"] {
        let over_zenoh = ask(&querier(&c, key).await, body.clone()).await.expect("plan succeeds");
        // Plans are deterministic: the very same reply, but for when it was computed.
        assert_eq!(unstamped(&over_zenoh), unstamped(&over_http), "{key}");
    }

    let mut sim = aligned();
    sim.max_time = 4.0;
    let body = serde_json::to_string(&sim).unwrap();
    let over_http: Value = web
        .post(format!("{base}/v1/simulate"))
        .header("content-type", "application/json")
        .body(body.clone())
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    for key in ["t1/simulate", "t1/instance/only/simulate"] {
        let over_zenoh: Value =
            serde_json::from_str(&ask(&querier(&c, key).await, body.clone()).await.expect("simulate succeeds"))
                .unwrap();
        assert_eq!(without_timing(over_zenoh), without_timing(over_http.clone()), "{key}");
    }
    assert!(over_http["trajectory"].as_array().unwrap().len() > 10);
    t.close().await;
}

/// A plan reply without when it was computed, until when it holds and how long it waited.
fn unstamped(body: &str) -> Value {
    let mut v: Value = serde_json::from_str(body).unwrap();
    let m = v.as_object_mut().unwrap();
    let computed = m.remove("computed_at").and_then(|t| t.as_f64());
    assert!(computed.is_some_and(|t| t > 1.7e9), "a plan says when it was computed: {body}");
    // Without a stamp the command holds one control period (dt, at most 1 s) past its computation.
    let valid = m.remove("valid_until").and_then(|t| t.as_f64());
    let period = valid.zip(computed).map(|(v, c)| v - c);
    assert!(m.contains_key("stamp") || period.is_some_and(|p| p > 0.0 && p <= 1.0 + 1e-6), "{body}");
    assert!(m.remove("queued").is_some_and(|t| t.as_f64().unwrap() >= 0.0));
    v
}

/// A simulate reply without its wall-clock figures.
fn without_timing(mut v: Value) -> Value {
    v["stats"].as_object_mut().unwrap().remove("plan_time_us");
    v
}

fn error_of(body: &str) -> Value {
    let v: Value = serde_json::from_str(body).unwrap_or_else(|e| panic!("error body is JSON ({e}): {body}"));
    v["error"].clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_payloads_get_reply_errors_naming_the_field() {
    let port = free_port();
    let (_svc, t) = instance("t2", "only", port, &[]).await;
    let c = client(&[port]).await;
    let plan = querier(&c, "t2/plan").await;
    let simulate = querier(&c, "t2/simulate").await;

    let e = error_of(&ask(&plan, "this is not json").await.unwrap_err());
    assert_eq!(e["code"], "invalid_request");
    assert!(e["message"].as_str().unwrap().contains("not valid JSON"), "{e}");

    let mut v = serde_json::to_value(aligned().plan_at_start()).unwrap();
    v["state"]["position"] = json!("north");
    let e = error_of(&ask(&plan, v.to_string()).await.unwrap_err());
    assert_eq!((e["code"].as_str(), e["field"].as_str()), (Some("invalid_request"), Some("state.position")), "{e}");

    let mut v = serde_json::to_value(aligned().plan_at_start()).unwrap();
    v["planner"]["dt"] = json!(0);
    let e = error_of(&ask(&plan, v.to_string()).await.unwrap_err());
    assert_eq!(e["field"], "planner.dt", "{e}");

    let mut v = serde_json::to_value(aligned()).unwrap();
    v["planner"]["dt"] = json!(0.0);
    let e = error_of(&ask(&simulate, v.to_string()).await.unwrap_err());
    assert_eq!(e["field"], "planner.dt", "{e}");

    let e = error_of(&ask(&simulate, "").await.unwrap_err());
    assert_eq!(e["code"], "invalid_request");

    // Still serving.
    let ok: Value =
        serde_json::from_str(&ask(&plan, serde_json::to_string(&aligned().plan_at_start()).unwrap()).await.unwrap())
            .unwrap();
    assert_eq!(ok["status"], "ok");

    // A bad state message gets its error on .../error, with its seq.
    let errors = c.declare_subscriber("t2/vehicle/v/error").await.unwrap();
    let publisher = matched_publisher(&c, "t2/vehicle/v/state").await;
    publisher.put(json!({ "seq": 7, "state": { "position": [0, 0], "heading": "east" } }).to_string()).await.unwrap();
    let s = tokio::time::timeout(WAIT, errors.recv_async()).await.unwrap().unwrap();
    let v: Value = serde_json::from_slice(&s.payload().to_bytes()).unwrap();
    assert_eq!((v["seq"].as_u64(), v["error"]["field"].as_str()), (Some(7), Some("state.heading")), "{v}");
    t.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twenty_states_get_twenty_commands_in_order() {
    let port = free_port();
    let (_svc, t) = instance("t3", "only", port, &[]).await;
    let c = client(&[port]).await;
    let commands = c.declare_subscriber("t3/vehicle/uav1/command").await.unwrap();
    let publisher = matched_publisher(&c, "t3/vehicle/uav1/state").await;

    // Fly the vehicle with the library's own model, one step per command.
    let req = aligned();
    let response = hybrid_dwa::vehicle::Response::new(&req.vehicle, req.planner.dt, req.planner.envelope);
    let mut pose = hybrid_dwa::vehicle::Pose::new((&req.start).into());
    let mut seqs = Vec::new();
    for seq in 0..20u64 {
        // The state as the service will read it (serde_json's float parsing is not bit-exact).
        let state: StateSpec =
            serde_json::from_str(&serde_json::to_string(&StateSpec::from(&pose.state)).unwrap()).unwrap();
        publisher.put(state_msg(&req, state, seq, seq == 0)).await.unwrap();
        let s = tokio::time::timeout(WAIT, commands.recv_async()).await.expect("a command in time").unwrap();
        let v = payload(&s);
        // Exactly the /v1/plan reply for this state, plus seq and instance, stamped as the
        // service stamps every plan (when, and after how long a wait).
        let mut plan = req.plan_at_start();
        plan.state = state;
        let direct = as_received(&Engine::default().plan(&plan).unwrap());
        let mut stripped = unstamped(&v.to_string());
        stripped.as_object_mut().unwrap().remove("seq");
        stripped.as_object_mut().unwrap().remove("instance");
        assert_eq!(stripped, direct, "seq {seq}");
        assert_eq!(v["instance"], "only");
        seqs.push(v["seq"].as_u64().unwrap());
        let cmd: [f64; 3] = serde_json::from_value(v["command"].clone()).unwrap();
        pose = response.step(&pose, &cmd.into());
    }
    assert_eq!(seqs, (0..20).collect::<Vec<_>>());
    assert!(pose.state.x > 20.0, "the vehicle moved toward the goal: {:?}", pose.state);
    t.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_state_older_than_one_answered_is_refused_naming_seq() {
    let port = free_port();
    let (_svc, t) = instance("t7", "only", port, &[]).await;
    let c = client(&[port]).await;
    let commands = c.declare_subscriber("t7/vehicle/uav1/command").await.unwrap();
    let errors = c.declare_subscriber("t7/vehicle/uav1/error").await.unwrap();
    let publisher = matched_publisher(&c, "t7/vehicle/uav1/state").await;
    let req = aligned();
    let state = StateSpec::from(&hybrid_dwa::vehicle::State::from(&req.start));
    publisher.put(state_msg(&req, state, 9, true)).await.unwrap();
    let s = tokio::time::timeout(WAIT, commands.recv_async()).await.expect("a command for seq 9").unwrap();
    assert_eq!(payload(&s)["seq"], 9);
    // Delivered late (reordered, or replayed by someone on the network): seq 5, then 9 again.
    for stale in [5u64, 9] {
        publisher.put(state_msg(&req, state, stale, false)).await.unwrap();
        let e = tokio::time::timeout(WAIT, errors.recv_async()).await.expect("an error for the stale state").unwrap();
        let v = payload(&e);
        assert_eq!((v["error"]["field"].as_str(), v["seq"].as_u64()), (Some("seq"), Some(stale)), "{v}");
    }
    // A newer one is planned as usual, and no command ever answered the stale ones.
    publisher.put(state_msg(&req, state, 10, false)).await.unwrap();
    let s = tokio::time::timeout(WAIT, commands.recv_async()).await.expect("a command for seq 10").unwrap();
    assert_eq!(payload(&s)["seq"], 10);
    assert!(commands.try_recv().unwrap().is_none());
    // A ground station that restarts counts from 0 again, sending its context with the first state.
    publisher.put(state_msg(&req, state, 0, true)).await.unwrap();
    let s = tokio::time::timeout(WAIT, commands.recv_async()).await.expect("a command after the restart").unwrap();
    assert_eq!(payload(&s)["seq"], 0);
    assert_eq!(t.stream_stats().stale, 2);
    t.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_burst_of_states_is_coalesced_to_the_newest() {
    let port = free_port();
    let (_svc, t) = instance("t4", "only", port, &[]).await;
    let c = client(&[port]).await;
    let commands = c.declare_subscriber("t4/vehicle/burst/command").await.unwrap();
    let publisher = matched_publisher(&c, "t4/vehicle/burst/state").await;
    let req = aligned();
    // The context first (and its map built), so the burst below is only states.
    publisher.put(state_msg(&req, req.start, 0, true)).await.unwrap();
    let first = payload(&tokio::time::timeout(WAIT, commands.recv_async()).await.unwrap().unwrap());
    assert_eq!(first["seq"], 0);

    // 50 states at once, a little apart so each is a new state.
    for seq in 1..=50u64 {
        let mut s = req.start;
        s.position[0] += seq as f64 * 0.1;
        publisher.put(state_msg(&req, s, seq, false)).await.unwrap();
    }
    let mut seqs = Vec::new();
    while seqs.last() != Some(&50) {
        let s =
            tokio::time::timeout(WAIT, commands.recv_async()).await.expect("the last state gets its command").unwrap();
        let v = payload(&s);
        // Each command answers the state it names.
        let mut plan = req.plan_at_start();
        plan.state.position[0] += v["seq"].as_f64().unwrap() * 0.1;
        assert_eq!(v["command"], as_received(&Engine::default().plan(&plan).unwrap())["command"]);
        seqs.push(v["seq"].as_u64().unwrap());
    }
    eprintln!("burst of 50: {} commands for seqs {seqs:?}", seqs.len());
    assert!(seqs.len() < 50, "a burst is coalesced, not queued: {seqs:?}");
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "newest first, never back in time: {seqs:?}");
    // Nothing waits any more: every state was either planned or overwritten by a newer one.
    let stats = t.stream_stats();
    assert_eq!(stats.planned + stats.coalesced, 51, "{stats:?}");
    assert_eq!(stats.vehicles, 1);
    // And the stream is idle again: a new state is answered at once.
    publisher.put(state_msg(&req, req.start, 51, false)).await.unwrap();
    let v = payload(&tokio::time::timeout(WAIT, commands.recv_async()).await.unwrap().unwrap());
    assert_eq!(v["seq"], 51);
    t.close().await;
}

/// One round of a fleet: every vehicle publishes state `seq` and waits for its command; a vehicle
/// without an answer after a while resends (membership changes take a moment to reach everyone).
/// Returns which instance answered each vehicle.
async fn round(
    c: &Session,
    commands: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    prefix: &str,
    fleet: &[String],
    req: &SimulateRequest,
    seq: u64,
) -> Vec<String> {
    let mut answered: Vec<Option<String>> = vec![None; fleet.len()];
    let t0 = Instant::now();
    while answered.iter().any(Option::is_none) {
        assert!(
            t0.elapsed() < WAIT,
            "round {seq}: no command for {:?}",
            fleet.iter().zip(&answered).filter(|(_, a)| a.is_none()).map(|(v, _)| v).collect::<Vec<_>>()
        );
        for (v, a) in fleet.iter().zip(&answered) {
            if a.is_none() {
                let mut s = req.start;
                s.position[1] += seq as f64 * 0.1;
                c.put(format!("{prefix}/vehicle/{v}/state"), state_msg(req, s, seq, seq == 0)).await.unwrap();
            }
        }
        let resend = Instant::now() + Duration::from_secs(2);
        while answered.iter().any(Option::is_none) {
            let Ok(Ok(s)) = tokio::time::timeout_at(resend.into(), commands.recv_async()).await else { break };
            let v = payload(&s);
            let id = s.key_expr().as_str().split('/').nth(2).unwrap().to_string();
            if v["seq"].as_u64() == Some(seq) {
                let i = fleet.iter().position(|f| *f == id).unwrap();
                answered[i] = Some(v["instance"].as_str().unwrap().to_string());
            }
        }
    }
    answered.into_iter().map(Option::unwrap).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_instances_share_a_fleet_and_one_takes_over_when_the_other_stops() {
    let (pa, pb) = (free_port(), free_port());
    let (_sa, a) = instance("t5", "a", pa, &[]).await;
    let (_sb, b) = instance("t5", "b", pb, &[pa]).await;
    until("the instances to see each other", || a.live_instances().len() == 2 && b.live_instances().len() == 2).await;
    // Peers do not relay for each other: the ground station talks to both.
    let c = client(&[pa, pb]).await;
    let commands = c.declare_subscriber("t5/vehicle/*/command").await.unwrap();
    // Both instances' declarations have reached the client (and each answers on its own key).
    for id in ["a", "b"] {
        let q = querier(&c, &format!("t5/instance/{id}/plan")).await;
        assert!(ask(&q, serde_json::to_string(&aligned().plan_at_start()).unwrap()).await.is_ok());
    }

    let fleet: Vec<String> = (0..8).map(|i| format!("uav{i}")).collect();
    let expected: Vec<&str> = fleet.iter().map(|v| shard::owner(["a", "b"], v).unwrap()).collect();
    assert!(expected.contains(&"a") && expected.contains(&"b"), "the test fleet spans both: {expected:?}");
    let req = aligned();
    for seq in 0..3 {
        let by = round(&c, &commands, "t5", &fleet, &req, seq).await;
        assert_eq!(by, expected, "round {seq}: each vehicle planned by its owner");
    }
    assert!(a.stream_stats().planned > 0 && b.stream_stats().planned > 0);

    // b goes away; a already holds every vehicle's context, so no world needs resending.
    b.close().await;
    until("a to see b leave", || a.live_instances() == ["a"]).await;
    for seq in 3..6 {
        let by = round(&c, &commands, "t5", &fleet, &req, seq).await;
        assert!(by.iter().all(|i| i == "a"), "round {seq}: {by:?}");
    }
    assert_eq!(a.stream_stats().errors, 0, "no vehicle lacked its context");
    a.close().await;
}

/// The real binary: `hdwa serve` with the contract's zenoh flags (a JSON5 config file turning
/// multicast off, an explicit listen endpoint, a prefix) answers a plan query over zenoh with the
/// same reply as its HTTP listener, and announces itself by liveliness.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_serves_zenoh_beside_http() {
    let port = free_port();
    let dir = std::env::temp_dir().join(format!("hdwa-zenoh-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("zenoh.json5");
    std::fs::write(&cfg, "{ mode: 'peer', scouting: { multicast: { enabled: false } } }\n").unwrap();
    let listen = format!("tcp/127.0.0.1:{port}");
    let (mut child, base) = crate::common::spawn_hdwa(&[
        "serve",
        "--http",
        "127.0.0.1:0",
        "--zenoh-prefix",
        "e2e/hdwa",
        "--zenoh-instance",
        "bin-1",
        "--zenoh-config",
        cfg.to_str().unwrap(),
        "--zenoh-listen",
        &listen,
    ]);

    let s = client(&[port]).await;
    let q = querier(&s, "e2e/hdwa/plan").await;
    let sc = hybrid_dwa::scenarios::by_name("aligned").unwrap();
    let body = serde_json::to_string(&sc.request.plan_at_start()).unwrap();
    let over_zenoh = unstamped(&ask(&q, body.clone()).await.expect("a plan reply"));
    let over_http = reqwest::Client::new()
        .post(format!("{base}/v1/plan"))
        .header("content-type", "application/json")
        .body(body)
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(over_zenoh, unstamped(&over_http));
    let tokens = s.liveliness().get("e2e/hdwa/instance/*").await.unwrap();
    let token = tokio::time::timeout(WAIT, tokens.recv_async()).await.expect("a token in time").expect("one token");
    assert_eq!(token.result().unwrap().key_expr().as_str(), "e2e/hdwa/instance/bin-1");

    s.close().await.unwrap();
    let _ = std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    assert!(child.wait().unwrap().success());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A map as sensors give it (a grid in base64, a scan, a point set) over the plan queryable: the
/// same bytes as over HTTP, and a bad grid refused naming its field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sensed_obstacles_are_planned_on_over_zenoh_as_over_http() {
    let port = free_port();
    let (svc, t) = instance("t9", "only", port, &[]).await;
    let base = http(svc.clone()).await;
    let c = client(&[port]).await;
    // 20 x 10 cells of 1 m from (40, -5): a block ahead, its middle rows occupied.
    let data: Vec<i64> = (0..200).map(|k| if (60..140).contains(&k) { 100 } else { 0 }).collect();
    let body = json!({
        "world": {"obstacles": [
            {"type": "occupancy_grid", "origin": [40, -5], "resolution": 1.0, "width": 20, "height": 10, "data": data},
            {"type": "scan", "origin": [0, 0], "angle_min": -0.5, "angle_increment": 0.1, "ranges": [30, 31, null, 32, 33], "range_max": 50},
            {"type": "points", "points": [[20, 15], [21, 15]]},
        ]},
        "state": {"position": [0, 0], "velocity": [3, 0, 0]},
        "goal": {"position": [100, 0]},
    });
    let over_http = reqwest::Client::new().post(format!("{base}/v1/plan")).json(&body).send().await.unwrap();
    assert_eq!(over_http.status(), 200);
    let over_http = over_http.text().await.unwrap();
    let plan = querier(&c, "t9/plan").await;
    assert_eq!(unstamped(&ask(&plan, body.to_string()).await.expect("plan succeeds")), unstamped(&over_http));
    let mut bad = body.clone();
    bad["world"]["obstacles"][0]["height"] = json!(11);
    assert_eq!(error_of(&ask(&plan, bad.to_string()).await.unwrap_err())["field"], "world.obstacles.0.data");
    t.close().await;
}
