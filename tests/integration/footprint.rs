//! The vehicle's real shape over HTTP: `vehicle.footprint`, a polygon in the body frame (x forward,
//! y starboard). A rectangular robot flies lengthwise through a slot a few centimetres wider than
//! itself, which its circumscribed circle cannot pass; clearances are measured from the polygon;
//! bad outlines are refused by name.

use crate::common::{Server, post};
use serde_json::{Value, json};

/// The BARN robot's body: 0.508 x 0.430 m about its centre (circumscribed radius 0.333 m).
fn rectangle() -> Value {
    json!([[0.254, 0.215], [0.254, -0.215], [-0.254, -0.215], [-0.254, 0.215]])
}

fn robot(footprint: Option<Value>) -> Value {
    let mut v = json!({"vx_max": 1.0, "vx_min": 0.0, "vy_max": 0.5, "ax_max": 1.0, "ay_max": 1.0, "omega_max": 1.57,
                       "omega_dot_max": 3.0, "transition_speed": 1.0, "radius": 0.333, "tau_x": 0.5, "tau_y": 0.7, "tau_omega": 0.3});
    if let Some(f) = footprint {
        v["footprint"] = f;
    }
    v
}

/// A 3 m slot along x (north), `width` m wide, between two walls, with the robot lined up before it.
fn slot_flight(width: f64, vehicle: Value) -> Value {
    // Each wall reaches past the bounds: the slot is the only way.
    let wall = |y: f64| json!({"type": "rectangle", "center": [3.0, y], "size": [3.0, 3.0], "rotation": 0.0});
    json!({
        "vehicle": vehicle,
        "planner": {"mode": "nonholonomic", "horizon": 3.0, "dt": 0.2},
        "world": {"obstacles": [wall(1.5 + width / 2.0), wall(-1.5 - width / 2.0)], "bounds": {"min": [-1.0, -3.0], "max": [8.0, 3.0]}},
        "start": {"position": [0.0, 0.0], "heading": 0.0, "velocity": [0.0, 0.0, 0.0]},
        "goal": {"position": [6.5, 0.0], "radius": 0.3},
        "max_time": 40.0
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_rectangle_passes_a_slot_its_circle_cannot_and_clearance_is_measured_from_it() {
    let server = Server::default().await;
    let client = reqwest::Client::new();
    // 0.47 m: 4 cm wider than the robot, 0.2 m narrower than its circle.
    let (status, _, reply) =
        post(&client, &server.url("/v1/simulate"), &slot_flight(0.47, robot(Some(rectangle())))).await;
    assert_eq!(status, 200, "{reply}");
    assert_eq!(reply["outcome"], "reached", "{}", reply["outcome"]);
    let min = reply["min_clearance"].as_f64().unwrap();
    // Through the slot the sides are at most 2 cm off: clearance from the polygon, not the circle
    // (which would read negative there) nor the centre.
    assert!(min > 0.0 && min <= 0.02 + 1e-9, "min clearance {min}");
    let inside = reply["trajectory"].as_array().unwrap().iter().filter(|p| {
        let x = p["position"][0].as_f64().unwrap();
        (2.0..4.0).contains(&x)
    });
    for p in inside {
        let y = p["position"][1].as_f64().unwrap();
        assert!(y.abs() < 0.02, "in the slot the centre stays within 2 cm of its middle: {p}");
        assert!(p["clearance"].as_f64().unwrap() > 0.0, "{p}");
    }

    // The same robot as its circle cannot get through: it stops short, and touches nothing.
    let (status, _, reply) = post(&client, &server.url("/v1/simulate"), &slot_flight(0.47, robot(None))).await;
    assert_eq!(status, 200, "{reply}");
    assert_ne!(reply["outcome"], "reached");
    assert_ne!(reply["outcome"], "collided");
    assert!(reply["min_clearance"].as_f64().unwrap() > 0.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_measures_the_outline_at_its_heading() {
    let server = Server::default().await;
    let client = reqwest::Client::new();
    // Lined up with the slot, in it: a plan. Turned across it, the outline overlaps the walls: the
    // state is refused, naming the position.
    let req = slot_flight(0.47, robot(Some(rectangle())));
    let plan = |heading: f64| {
        json!({"vehicle": req["vehicle"], "planner": req["planner"], "world": req["world"],
               "state": {"position": [3.0, 0.0], "heading": heading, "velocity": [0.5, 0.0, 0.0]}, "goal": req["goal"]})
    };
    let (status, _, reply) = post(&client, &server.url("/v1/plan"), &plan(0.0)).await;
    assert_eq!(status, 200, "{reply}");
    assert_eq!(reply["status"], "ok", "{reply}");
    let (status, _, reply) = post(&client, &server.url("/v1/plan"), &plan(1.2)).await;
    assert_eq!(status, 400, "{reply}");
    assert_eq!(reply["error"]["field"], "state.position", "{reply}");
    assert!(reply["error"]["message"].as_str().unwrap().contains("outline"), "{reply}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_outlines_are_refused_by_name() {
    let server = Server::default().await;
    let client = reqwest::Client::new();
    let cases = [
        (json!([[1.0, 0.0], [0.0, 1.0]]), 400, "vehicle.footprint", "at least 3"),
        (json!([[0.4, 0.2], [-0.3, -0.2], [0.3, -0.2], [-0.3, 0.3]]), 400, "vehicle.footprint", "cross"),
        (json!([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]), 400, "vehicle.footprint", "origin"),
        (json!([[0.3, "a"], [0.0, 0.3], [-0.3, 0.0]]), 400, "vehicle", ""),
        (
            Value::Array(
                (0..100)
                    .map(|k| {
                        let a = k as f64 * 0.0628;
                        json!([0.3 * a.cos(), 0.3 * a.sin()])
                    })
                    .collect(),
            ),
            413,
            "vehicle.footprint",
            "64",
        ),
    ];
    for (footprint, code, field, words) in cases {
        let (status, _, reply) =
            post(&client, &server.url("/v1/simulate"), &slot_flight(0.47, robot(Some(footprint.clone())))).await;
        assert_eq!(status, code, "{footprint}: {reply}");
        assert!(reply["error"]["field"].as_str().unwrap_or("").starts_with(field), "{footprint}: {reply}");
        assert!(reply["error"]["message"].as_str().unwrap().contains(words), "{footprint}: {reply}");
    }
}
