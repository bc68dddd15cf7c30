//! Waypoint routes over HTTP: a vehicle flies through each waypoint in order without stopping,
//! the reply gives each pass time, and the flight is `reached` at the last; a plan along a route
//! names the waypoint it flies to; bad routes get a 400 naming the waypoint.

use crate::common::{Server, post};
use serde_json::{Value, json};

/// Four waypoints zigzagging north 150 m apart (a holonomic vehicle holds its heading and cannot
/// fly backward), with a post or a wall across each leg to fly round.
fn world() -> Value {
    json!({"obstacles": [
        {"type": "circle", "center": [225, 0], "radius": 15},
        {"type": "rectangle", "center": [375, 0], "size": [10, 30]},
        {"type": "circle", "center": [525, 0], "radius": 10},
    ], "bounds": {"min": [-60, -150], "max": [660, 150]}})
}

const ROUTE: [[f64; 2]; 4] = [[150.0, -40.0], [300.0, 40.0], [450.0, -40.0], [600.0, 40.0]];

fn route(radius: f64) -> Value {
    Value::Array(ROUTE.iter().map(|p| json!({"position": p, "radius": radius})).collect())
}

fn speed(p: &Value) -> f64 {
    p["velocity"][0].as_f64().unwrap().hypot(p["velocity"][1].as_f64().unwrap())
}

/// The trajectory's first point at or after `t`.
fn at(trajectory: &[Value], t: f64) -> &Value {
    trajectory.iter().find(|p| p["t"].as_f64().unwrap() >= t - 1e-9).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_route_is_flown_through_in_order_without_stopping() {
    let s = Server::default().await;
    let client = reqwest::Client::new();
    for mode in ["holonomic", "nonholonomic", "hybrid"] {
        let body = json!({
            "world": world(), "start": {"position": [0, 0]}, "route": route(5.0),
            "planner": {"mode": mode}, "max_time": 200,
        });
        let (status, _, r) = post(&client, &s.url("/v1/simulate"), &body).await;
        assert_eq!(status, 200, "{r}");
        assert_eq!(r["outcome"], "reached", "{mode}");
        let passed: Vec<f64> = r["passed"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
        assert_eq!(passed.len(), ROUTE.len(), "{mode}: {passed:?}");
        assert!(passed.windows(2).all(|w| w[0] < w[1]), "{mode}: in order {passed:?}");
        assert!((passed[3] - r["time"].as_f64().unwrap()).abs() < 1e-9, "{mode}: the last pass is the arrival");
        let trajectory = r["trajectory"].as_array().unwrap();
        // Each waypoint is passed where the flight comes within its radius: the path does.
        for (k, w) in ROUTE.iter().enumerate() {
            let near = trajectory
                .windows(2)
                .filter(|p| {
                    p[1]["t"].as_f64().unwrap() >= passed[k] - 1e-9 && p[0]["t"].as_f64().unwrap() <= passed[k] + 1e-9
                })
                .map(|p| {
                    let (a, b) = (&p[0]["position"], &p[1]["position"]);
                    let (ax, ay, bx, by) = (
                        a[0].as_f64().unwrap(),
                        a[1].as_f64().unwrap(),
                        b[0].as_f64().unwrap(),
                        b[1].as_f64().unwrap(),
                    );
                    let (ux, uy) = (bx - ax, by - ay);
                    let len2 = (ux * ux + uy * uy).max(1e-12);
                    let f = (((w[0] - ax) * ux + (w[1] - ay) * uy) / len2).clamp(0.0, 1.0);
                    (ax + f * ux - w[0]).hypot(ay + f * uy - w[1])
                })
                .fold(f64::INFINITY, f64::min);
            assert!(near <= 5.0 + 1e-6, "{mode}: waypoint {k} passed at {} s but the path is {near} m off", passed[k]);
        }
        // Through, not to: at each waypoint before the last the vehicle is still flying on.
        let top = r["stats"]["max_speed"].as_f64().unwrap();
        let speeds: Vec<f64> = passed[..3].iter().map(|t| speed(at(trajectory, *t))).collect();
        println!("{mode}: speeds at the waypoints {speeds:?}, top {top}");
        for (k, v) in speeds.iter().enumerate() {
            assert!(*v > 0.2 * top, "{mode}: {v} m/s at waypoint {k} (top {top})");
        }
        assert!(r["min_clearance"].as_f64().unwrap() > 0.0);
        // Sequenced by hand, one goal after the other, each leg starting as the last one ended
        // (within the radius, at the speed the planner arrives with, not knowing what comes next).
        let (mut t, mut start) = (0.0, json!({"position": [0, 0]}));
        for w in ROUTE {
            let leg = json!({"world": world(), "start": start, "goal": {"position": w, "radius": 5.0}, "planner": {"mode": mode}, "max_time": 200});
            let (status, _, r) = post(&client, &s.url("/v1/simulate"), &leg).await;
            assert_eq!((status, &r["outcome"]), (200, &json!("reached")), "{mode}: {r}");
            t += r["time"].as_f64().unwrap();
            let last = r["trajectory"].as_array().unwrap().last().unwrap().clone();
            start = json!({"position": last["position"], "heading": last["heading"], "velocity": last["velocity"]});
        }
        let routed = r["time"].as_f64().unwrap();
        println!("{mode}: route {routed:.1} s, legs one by one {t:.1} s, passes {passed:?}");
        // A vehicle that turns carries its speed into the next leg lined up with it. One that holds
        // its heading flies each leg at the speed its body axes allow along it, whatever came
        // before: it may take a control period or two longer than a hand-sequenced flight (it
        // measured 0.2 s over 65 s), never more.
        if mode == "holonomic" {
            assert!(routed <= t + 0.4 + 1e-9, "{mode}: the route took {routed} s, the legs one by one {t} s");
        } else {
            assert!(routed < t, "{mode}: the route took {routed} s, the legs one by one {t} s");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_along_a_route_names_its_waypoint() {
    let s = Server::default().await;
    let client = reqwest::Client::new();
    let plan = |position: [f64; 2]| json!({"world": world(), "state": {"position": position, "velocity": [10, 0, 0]}, "route": route(5.0)});
    let (status, _, r) = post(&client, &s.url("/v1/plan"), &plan([0.0, 0.0])).await;
    assert_eq!((status, r["waypoint"].as_u64()), (200, Some(0)), "{r}");
    // Inside the first waypoint's radius, the plan flies on to the second.
    let (status, _, r) = post(&client, &s.url("/v1/plan"), &plan([148.0, -38.0])).await;
    assert_eq!((status, r["waypoint"].as_u64()), (200, Some(1)), "{r}");
    assert!(r["command"][0].as_f64().unwrap() > 5.0, "it does not stop at a waypoint flown through: {}", r["command"]);
    // Without a route there is no waypoint to name.
    let (status, _, r) = post(
        &client,
        &s.url("/v1/plan"),
        &json!({"world": world(), "state": {"position": [0, 0]}, "goal": {"position": [100, 0]}}),
    )
    .await;
    assert!(status == 200 && r.get("waypoint").is_none(), "{r}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_routes_get_a_400_naming_the_waypoint() {
    let s = Server::default().await;
    let client = reqwest::Client::new();
    let with = |route: Value| json!({"world": world(), "start": {"position": [0, 0]}, "route": route});
    let cases = [
        (with(json!([])), "route"),
        (with(json!([{"position": [100, 0]}, {"position": [225, 5]}])), "route.1.position"),
        (with(json!([{"position": [100, 0]}, {"position": [700, 0]}])), "route.1.position"),
        (with(json!([{"position": [100, 0], "radius": -1}])), "route.0.radius"),
        (with(json!([{"position": [100, 0], "speed": 3}])), "route.0.speed"),
        (
            json!({"world": world(), "start": {"position": [0, 0]}, "route": route(5.0), "goal": {"position": [0, 100]}}),
            "goal",
        ),
    ];
    for (body, field) in cases {
        let (status, _, r) = post(&client, &s.url("/v1/simulate"), &body).await;
        assert_eq!((status, r["error"]["field"].as_str()), (400, Some(field)), "{body}: {r}");
    }
}
