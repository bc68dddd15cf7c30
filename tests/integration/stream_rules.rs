//! The vehicle stream's admission rules over zenoh, as a ground station meets them: a context is
//! checked before it is stored and counted against the store's byte budget; a state stamped too
//! long ago is not planned; a state that assumes another context version than the one stored is
//! refused, and every command says which version it was planned against; a stored world holds no
//! moving obstacles.

use std::time::{SystemTime, UNIX_EPOCH};

use crate::common::zenoh::*;
use hybrid_dwa::server::zenoh::Settings;
use serde_json::{Value, json};

fn aligned() -> hybrid_dwa::api::SimulateRequest {
    hybrid_dwa::scenarios::by_name("aligned").unwrap().request
}

fn now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_secs_f64()
}

/// A state message as JSON, with the aligned scenario's start and whatever `extra` adds.
fn msg(seq: u64, extra: Value) -> String {
    let mut m = json!({ "seq": seq, "state": serde_json::to_value(aligned().start).unwrap() });
    m.as_object_mut().unwrap().extend(extra.as_object().unwrap().clone());
    m.to_string()
}

fn context() -> Value {
    let r = aligned();
    json!({ "world": r.world, "goal": r.goal })
}

struct Station {
    commands: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    errors: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    publisher: zenoh::pubsub::Publisher<'static>,
    _session: zenoh::Session,
}

impl Station {
    async fn new(port: u16, prefix: &str, vehicle: &str) -> Station {
        let s = client(&[port]).await;
        let commands = s.declare_subscriber(format!("{prefix}/vehicle/{vehicle}/command")).await.unwrap();
        let errors = s.declare_subscriber(format!("{prefix}/vehicle/{vehicle}/error")).await.unwrap();
        let publisher = matched_publisher(&s, &format!("{prefix}/vehicle/{vehicle}/state")).await;
        Station { commands, errors, publisher, _session: s }
    }

    /// Send one message and return the answer: `Ok(command)` or `Err(error message)`.
    async fn send(&self, m: String) -> Result<Value, Value> {
        self.publisher.put(m).await.unwrap();
        tokio::select! {
            c = self.commands.recv_async() => Ok(payload(&c.unwrap())),
            e = self.errors.recv_async() => Err(payload(&e.unwrap())),
            _ = tokio::time::sleep(WAIT) => panic!("no answer within {WAIT:?}"),
        }
    }
}

fn field(e: &Value) -> &str {
    e["error"]["field"].as_str().unwrap_or("")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_context_is_refused_whole_and_never_stored() {
    let port = free_port();
    let (_svc, t) = instance("r1", "only", port, &[]).await;
    let st = Station::new(port, "r1", "uav1").await;
    // A negative radius three obstacles in: refused, naming it, before anything is stored.
    let mut bad = context();
    bad["world"]["obstacles"] = json!([{"type": "circle", "center": [50, 5], "radius": 1},
        {"type": "circle", "center": [60, 5], "radius": 1}, {"type": "circle", "center": [70, 5], "radius": -1}]);
    let e = st.send(msg(0, bad)).await.unwrap_err();
    assert_eq!(field(&e), "world.obstacles.2.radius", "{e}");
    assert_eq!(t.stream_stats().context_bytes, 0);
    // So the next state finds no world, rather than a half-stored one.
    let e = st.send(msg(1, json!({}))).await.unwrap_err();
    assert_eq!(field(&e), "world", "{e}");
    // A planner setting that does not fit the stored vehicle is refused too; the good context
    // stays in place and the vehicle flies on.
    st.send(msg(2, context())).await.expect("a good context is planned");
    let e = st.send(msg(3, json!({ "planner": { "dt": 0.2, "horizon": 0.1 } }))).await.unwrap_err();
    assert!(field(&e).starts_with("planner."), "{e}");
    st.send(msg(4, json!({}))).await.expect("the stored context still flies");
    // A moving obstacle cannot be stored: it would start over from where it was given at every
    // later state. Refused naming its velocity; the stored world still flies.
    let mut moving = context();
    moving["world"]["obstacles"] = json!([{"type": "circle", "center": [50, 50], "radius": 1, "velocity": [0, -5]}]);
    let e = st.send(msg(5, moving)).await.unwrap_err();
    assert_eq!(field(&e), "world.obstacles.0.velocity", "{e}");
    st.send(msg(6, json!({}))).await.expect("the stored context still flies");
    t.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn worlds_are_charged_against_the_store_budget() {
    let port = free_port();
    // Room for one world of 200 circles, not two.
    let settings =
        Settings { prefix: "r2".into(), instance: Some("only".into()), context_bytes: 30_000, ..Settings::default() };
    let (_svc, t) = instance_with(settings, port, &[]).await;
    let mut big = context();
    big["world"]["obstacles"] = json!(
        (0..200)
            .map(|i| json!({"type": "circle", "center": [i as f64 * 3.0, 40.0], "radius": 0.5}))
            .collect::<Vec<_>>()
    );
    let a = Station::new(port, "r2", "a").await;
    a.send(msg(0, big.clone())).await.expect("the first world fits");
    let held = t.stream_stats().context_bytes;
    assert!(held > 15_000 && held <= 30_000, "{held}");
    let b = Station::new(port, "r2", "b").await;
    let e = b.send(msg(0, big.clone())).await.unwrap_err();
    assert_eq!((e["error"]["code"].as_str(), field(&e)), (Some("too_large"), "world"), "{e}");
    // A small world still fits beside it, and replacing a's world charges the difference only.
    b.send(msg(1, context())).await.expect("a small world fits");
    a.send(msg(1, big)).await.expect("the same vehicle may replace its own world");
    assert!(t.stream_stats().context_bytes <= 30_000);
    t.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_state_stamped_too_long_ago_is_not_planned() {
    let port = free_port();
    let (_svc, t) = instance("r3", "only", port, &[]).await;
    let st = Station::new(port, "r3", "uav1").await;
    let mut first = context();
    first["stamp"] = json!(now());
    st.send(msg(0, first)).await.expect("a fresh state is planned");
    for (seq, stamp) in [(1, now() - 5.0), (2, now() + 5.0)] {
        let e = st.send(msg(seq, json!({ "stamp": stamp }))).await.unwrap_err();
        assert_eq!(field(&e), "stamp", "{e}");
    }
    st.send(msg(3, json!({ "stamp": now() }))).await.expect("fresh again");
    // A state without a stamp is planned as before (stamps are optional).
    st.send(msg(4, json!({}))).await.expect("no stamp, no age check");
    assert_eq!(t.stream_stats().expired, 2);
    t.close().await;
}

/// A stored occupancy grid takes a costmap's block updates (`grid_update`, map_msgs/
/// OccupancyGridUpdate's layout): a wall written into a free grid changes the command, writing the
/// block free again gives back the first command exactly, and a block that does not fit is refused
/// naming its field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stored_grid_takes_block_updates() {
    let port = free_port();
    let (_svc, t) = instance("r6", "only", port, &[]).await;
    let a = Station::new(port, "r6", "a").await;
    let mut with_grid = context();
    let grid = json!({"type": "occupancy_grid", "origin": [20, -15], "resolution": 1, "width": 4, "height": 30,
        "data": vec![0; 120]});
    with_grid["world"]["obstacles"].as_array_mut().unwrap().push(grid);
    let free = a.send(msg(0, with_grid)).await.expect("the context is stored");
    // Cells i in [1, 3), j in [5, 25): a wall across the way at x in [21, 23], y in [-10, 10].
    let wall = |v: i64| json!({"grid_update": {"x": 1, "y": 5, "width": 2, "height": 20, "data": vec![v; 40]}});
    let walled = a.send(msg(1, wall(100))).await.expect("planned on the update");
    assert_ne!(walled["command"], free["command"], "the wall written into the grid changed nothing");
    let again = a.send(msg(2, wall(0))).await.expect("planned on the grid made free again");
    assert_eq!(again["command"], free["command"]);
    let bad = [
        (json!({"grid_update": {"x": 3, "y": 0, "width": 2, "height": 1, "data": [0, 0]}}), "grid_update.width"),
        (json!({"grid_update": {"x": 0, "y": 29, "width": 1, "height": 2, "data": [0, 0]}}), "grid_update.height"),
        (json!({"grid_update": {"x": 0, "y": 0, "width": 2, "height": 2, "data": [0, 0]}}), "grid_update.data"),
        (json!({"grid_update": {"x": 0, "y": 0, "width": 1, "height": 1, "data": [101]}}), "grid_update.data"),
        (json!({"grid_update": {"grid": 1, "x": 0, "y": 0, "width": 1, "height": 1, "data": [0]}}), "grid_update.grid"),
    ];
    for (k, (update, name)) in bad.into_iter().enumerate() {
        let e = a.send(msg(3 + k as u64, update)).await.unwrap_err();
        assert_eq!(field(&e), name, "{e}");
    }
    // The refused updates left the grid as it was.
    assert_eq!(a.send(msg(10, json!({}))).await.expect("planned")["command"], free["command"]);
    let b = Station::new(port, "r6", "b").await;
    let e = b.send(msg(0, wall(100))).await.unwrap_err();
    assert_eq!(field(&e), "world", "{e}");
    t.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_state_assuming_another_context_is_refused_naming_context() {
    let port = free_port();
    let (_svc, t) = instance("r4", "only", port, &[]).await;
    let st = Station::new(port, "r4", "uav1").await;
    let mut v1 = context();
    v1["context"] = json!(1);
    let c = st.send(msg(0, v1)).await.expect("context 1 is planned");
    assert_eq!(c["context"], 1);
    assert_eq!(st.send(msg(1, json!({ "context": 1 }))).await.expect("same version")["context"], 1);
    // The ground station moved on to context 2, but this instance never got it (it was down, or
    // the message was lost): it says so instead of planning against the world of version 1.
    let e = st.send(msg(2, json!({ "context": 2 }))).await.unwrap_err();
    assert_eq!(field(&e), "context", "{e}");
    let mut v2 = context();
    v2["context"] = json!(2);
    assert_eq!(st.send(msg(3, v2)).await.expect("context 2 resent")["context"], 2);
    t.close().await;
}

/// A stored context takes what the vehicle's sensors see with each state (`sensed`): it replaces
/// the world's sensed obstacles and keeps its drawn shapes and bounds, without the world resent.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stored_world_takes_sensed_updates_without_being_resent() {
    let port = free_port();
    let (_svc, t) = instance("r5", "only", port, &[]).await;
    let a = Station::new(port, "r5", "a").await;
    let first = a.send(msg(0, context())).await.expect("the context is stored");
    // A point set straight ahead of the vehicle (the aligned start heads north at [0, 0]): the
    // same state, planned on the updated world, gets another command.
    let ahead: Vec<[f64; 2]> = (0..40).map(|k| [25.0, -10.0 + k as f64 * 0.5]).collect();
    let seen =
        a.send(msg(1, json!({"sensed": [{"type": "points", "points": ahead}]}))).await.expect("planned on the update");
    assert_ne!(seen["command"], first["command"], "the sensed wall changed nothing");
    let held = t.stream_stats().context_bytes;
    // The next update replaces the last one: an empty scan leaves the drawn world alone.
    let cleared = a.send(msg(2, json!({"sensed": []}))).await.expect("planned on the drawn world");
    assert_eq!(cleared["command"], first["command"]);
    assert!(t.stream_stats().context_bytes < held, "the update's points were let go");
    // A drawn shape is no sensed obstacle; a bad grid is named inside `sensed`.
    let e = a.send(msg(3, json!({"sensed": [{"type": "circle", "center": [30, 0], "radius": 1}]}))).await.unwrap_err();
    assert_eq!(field(&e), "sensed.0", "{e}");
    let e = a.send(msg(4, json!({"sensed": [{"type": "occupancy_grid", "origin": [20, -5], "resolution": 1, "width": 3, "height": 3, "data": [0, 100]}]}))).await.unwrap_err();
    assert_eq!(field(&e), "sensed.0.data", "{e}");
    // Without a stored world there is nothing to update.
    let b = Station::new(port, "r5", "b").await;
    let e = b.send(msg(0, json!({"sensed": []}))).await.unwrap_err();
    assert_eq!(field(&e), "world", "{e}");
    t.close().await;
}

/// A route over the stream, with an origin held in the context: the states give their positions
/// in degrees, the commands name the waypoint they fly to, which advances as the states pass the
/// waypoints and never goes back, and carry lat and lon in their predicted paths.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_route_is_passed_waypoint_by_waypoint_and_the_origin_is_held() {
    use hybrid_dwa::geo::{Origin, Tangent};
    let port = free_port();
    let (_svc, _t) = instance("r6", "only", port, &[]).await;
    let st = Station::new(port, "r6", "uav1").await;
    let origin = Origin { lat: 35.68, lon: 139.77, alt: 40.0 };
    let t = Tangent::new(origin);
    let at = |p: [f64; 2]| {
        let (lat, lon) = t.lat_lon(p);
        json!({"lat": lat, "lon": lon})
    };
    let state = |p: [f64; 2]| json!({"position": at(p), "velocity": [10, 0, 0]});
    let first = json!({
        "seq": 0, "state": state([0.0, 0.0]), "origin": origin,
        "world": {"obstacles": [{"type": "circle", "center": at([150.0, 20.0]), "radius": 10}],
                  "bounds": {"min": [-50, -150], "max": [400, 150]}},
        "route": [{"position": at([100.0, 0.0])}, {"position": [200.0, 50.0]}, {"position": at([300.0, 0.0]), "radius": 3}],
    });
    let c = st.send(first.to_string()).await.unwrap();
    assert_eq!(c["waypoint"], 0, "{c}");
    let p = &c["predicted"][3];
    let [x, y] = t.local(p["lat"].as_f64().unwrap(), p["lon"].as_f64().unwrap());
    assert!(
        (x - p["position"][0].as_f64().unwrap()).abs() < 1e-3 && (y - p["position"][1].as_f64().unwrap()).abs() < 1e-3
    );
    // Later states give their positions in degrees without the origin: the context's stands.
    let c = st.send(json!({"seq": 1, "state": state([60.0, 0.0])}).to_string()).await.unwrap();
    assert_eq!(c["waypoint"], 0, "{c}");
    // The way from the last state crosses the first waypoint's disc: passed.
    let c = st.send(json!({"seq": 2, "state": state([108.0, 2.0])}).to_string()).await.unwrap();
    assert_eq!(c["waypoint"], 1, "{c}");
    // Still outside it later, but it was passed: the second waypoint is flown to.
    let c = st.send(json!({"seq": 3, "state": state([112.0, 10.0])}).to_string()).await.unwrap();
    assert_eq!(c["waypoint"], 1, "{c}");
    // A new origin without the world it is for is refused; the held one still plans.
    let moved = json!({"seq": 4, "state": {"position": [120, 12]}, "origin": {"lat": 35.7, "lon": 139.77}});
    assert_eq!(field(&st.send(moved.to_string()).await.unwrap_err()), "origin");
    let c = st.send(json!({"seq": 5, "state": state([196.0, 49.0])}).to_string()).await.unwrap();
    assert_eq!(c["waypoint"], 2, "{c}");
    // A goal alone ends the route.
    let c = st
        .send(json!({"seq": 6, "state": state([200.0, 45.0]), "goal": {"position": [250, 0]}}).to_string())
        .await
        .unwrap();
    assert!(c.get("waypoint").is_none(), "{c}");
}
