//! api/openapi.yaml must agree with what the server does: real replies of every route are checked
//! against the spec's schemas, and so are the built-in scenario requests. The reply schemas refuse
//! unknown properties, so a new reply field without a spec change fails here.

use crate::common::{Server, plan_request, post, scenario};
use serde_json::{Value, json};

fn spec() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/api/openapi.yaml")).unwrap();
    serde_yaml::from_str(&text).unwrap()
}

fn errors(spec: &Value, schema: &str, instance: &Value) -> Vec<String> {
    let root = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$ref": format!("#/components/schemas/{schema}"),
        "components": spec["components"],
    });
    let validator = jsonschema::validator_for(&root).unwrap();
    validator.iter_errors(instance).map(|e| format!("{} at {}", e, e.instance_path)).take(5).collect()
}

fn check(spec: &Value, schema: &str, instance: &Value) {
    let errors = errors(spec, schema, instance);
    assert!(errors.is_empty(), "{schema}: {errors:?}");
}

#[test]
fn the_schemas_do_refuse_what_they_should() {
    let spec = spec();
    let unknown = json!({"world": {}, "state": {"position": [0, 0]}, "goal": {"position": [1, 1]}, "extra": 1});
    assert!(!errors(&spec, "PlanRequest", &unknown).is_empty());
    let wrong_mode = json!({"world": {}, "state": {"position": [0, 0]}, "goal": {"position": [1, 1]}, "planner": {"mode": "rocket"}});
    assert!(!errors(&spec, "PlanRequest", &wrong_mode).is_empty());
    let negative_weight = json!({"world": {}, "state": {"position": [0, 0]}, "goal": {"position": [1, 1]}, "planner": {"weights": {"heading": -1}}});
    assert!(!errors(&spec, "PlanRequest", &negative_weight).is_empty());
    let no_status = json!({"command": [0, 0, 0], "score": {"heading": 1, "velocity": 1, "distance": 1, "total": 3}, "predicted": [], "candidates": {"evaluated": 1, "admissible": 1}});
    assert!(!errors(&spec, "PlanReply", &no_status).is_empty());
}

/// The schema a route's reply should match, read from the spec's paths (so the test follows the spec).
fn reply_schema(spec: &Value, path: &str, method: &str, status: &str) -> Value {
    let r = &spec["paths"][path][method]["responses"][status];
    let r = match r.get("$ref").and_then(Value::as_str) {
        Some(rf) => &spec["components"]["responses"][rf.rsplit('/').next().unwrap()],
        None => r,
    };
    r["content"]["application/json"]["schema"].clone()
}

fn check_reply(spec: &Value, path: &str, method: &str, status: u16, body: &Value) {
    let schema = reply_schema(spec, path, method, &status.to_string());
    assert!(!schema.is_null(), "the spec has no {status} reply for {method} {path}");
    let root = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "components": spec["components"],
        "allOf": [schema],
    });
    let validator = jsonschema::validator_for(&root).unwrap();
    let errors: Vec<String> =
        validator.iter_errors(body).map(|e| format!("{} at {}", e, e.instance_path)).take(5).collect();
    assert!(errors.is_empty(), "{method} {path} {status}: {errors:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn real_replies_match_the_spec() {
    let spec = spec();
    let s = Server::default().await;
    let c = reqwest::Client::new();

    let mut plan = plan_request("narrow-passage");
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &plan).await;
    check_reply(&spec, "/v1/plan", "post", status, &r);
    plan["evaluation"] = json!(true);
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &plan).await;
    check_reply(&spec, "/v1/plan", "post", status, &r);
    let mut paper = plan_request("aligned");
    paper["planner"]["objective"] = json!("paper");
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &paper).await;
    check_reply(&spec, "/v1/plan", "post", status, &r);
    paper["planner"]["objective"] = json!("navigation");
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &paper).await;
    assert_eq!(status, 200, "{r}");
    check_reply(&spec, "/v1/plan", "post", status, &r);

    let (status, _, r) = post(&c, &s.url("/v1/simulate"), &scenario("aligned")).await;
    check_reply(&spec, "/v1/simulate", "post", status, &r);
    // A moving obstacle in the request (valid by the spec) and a `struck` outcome in the reply.
    let run_down = json!({
        "world": {"obstacles": [
            {"type": "rectangle", "center": [0, 4], "size": [400, 3]},
            {"type": "rectangle", "center": [0, -4], "size": [400, 3]},
            {"type": "circle", "center": [80, 0], "radius": 1, "velocity": [-40, 0]},
        ]},
        "start": {"position": [0, 0]}, "goal": {"position": [-150, 0]}, "max_time": 30,
    });
    check(&spec, "SimulateRequest", &run_down);
    // A flight given in degrees, with a GeoJSON zone: lat and lon in the reply.
    let degrees = json!({
        "origin": {"lat": 59.33, "lon": 18.06, "alt": 30.0},
        "world": {"geojson": {"type": "Polygon", "coordinates": [[[18.0605, 59.3302], [18.0606, 59.3302], [18.0606, 59.3303], [18.0605, 59.3302]]]}},
        "start": {"position": {"lat": 59.33, "lon": 18.06}}, "goal": {"position": [40, 40]}, "max_time": 30,
    });
    check(&spec, "SimulateRequest", &degrees);
    let (status, _, r) = post(&c, &s.url("/v1/simulate"), &degrees).await;
    assert!(status == 200 && r["trajectory"][0]["lat"].is_f64(), "{r}");
    check_reply(&spec, "/v1/simulate", "post", status, &r);
    // A route instead of a goal: pass times in the flight, the waypoint in a plan.
    let routed = json!({"world": {}, "start": {"position": [0, 0]}, "route": [{"position": [60, 10]}, {"position": [120, -10], "radius": 3}], "max_time": 60});
    check(&spec, "SimulateRequest", &routed);
    let (status, _, r) = post(&c, &s.url("/v1/simulate"), &routed).await;
    assert!(status == 200 && r["passed"].as_array().map(Vec::len) == Some(2), "{r}");
    check_reply(&spec, "/v1/simulate", "post", status, &r);
    let plan = json!({"world": {}, "state": {"position": [0, 0]}, "route": routed["route"]});
    check(&spec, "PlanRequest", &plan);
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &plan).await;
    assert!(status == 200 && r["waypoint"] == 0, "{r}");
    check_reply(&spec, "/v1/plan", "post", status, &r);
    let (status, _, r) = post(&c, &s.url("/v1/simulate"), &run_down).await;
    assert_eq!(r["outcome"], "struck");
    check_reply(&spec, "/v1/simulate", "post", status, &r);

    // A fleet: two vehicles swapping places.
    let fleet = json!({"world": {"obstacles": []}, "max_time": 60, "vehicles": [
        {"start": {"position": [0, 0]}, "goal": {"position": [120, 0]}},
        {"start": {"position": [120, 0], "heading": std::f64::consts::PI}, "goal": {"position": [0, 0]}},
    ]});
    check(&spec, "FleetRequest", &fleet);
    let (status, _, r) = post(&c, &s.url("/v1/fleet"), &fleet).await;
    assert_eq!(status, 200, "{r}");
    check_reply(&spec, "/v1/fleet", "post", status, &r);

    let r: Value = c.get(s.url("/v1/scenarios")).send().await.unwrap().json().await.unwrap();
    check_reply(&spec, "/v1/scenarios", "get", 200, &r);
    let r: Value = c.get(s.url("/v1/objectives")).send().await.unwrap().json().await.unwrap();
    check_reply(&spec, "/v1/objectives", "get", 200, &r);
    let r: Value = c.get(s.url("/healthz")).send().await.unwrap().json().await.unwrap();
    check_reply(&spec, "/healthz", "get", 200, &r);

    // Errors.
    let mut bad = plan_request("aligned");
    bad["planner"]["dt"] = json!(0);
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &bad).await;
    assert_eq!(status, 400);
    check_reply(&spec, "/v1/plan", "post", status, &r);
    bad["planner"]["dt"] = json!(0.2);
    bad["planner"]["horizon"] = json!(1000);
    let (status, _, r) = post(&c, &s.url("/v1/plan"), &bad).await;
    assert_eq!(status, 413);
    check_reply(&spec, "/v1/plan", "post", status, &r);
}

#[test]
fn scenario_files_and_the_contract_examples_are_valid_requests() {
    let spec = spec();
    for s in hybrid_dwa::scenarios::builtin() {
        check(&spec, "Scenario", &serde_json::to_value(&s).unwrap());
    }
    // The spec's shared pieces, verbatim.
    let example = json!({
        "vehicle": { "vx_max": 30, "vx_min": 0, "vy_max": 5, "ax_max": 4, "ay_max": 4,
                     "omega_max": 0.349, "omega_dot_max": 1.047, "bank_max": 0.349,
                     "transition_speed": 15, "radius": 1.5 },
        "planner": { "mode": "hybrid", "speed_resolution": 1, "turn_rate_resolution": 0.01745,
                     "weights": { "heading": 1.0, "velocity": 1.0, "distance": 0.5 },
                     "horizon": 5, "dt": 0.2, "obstacle_influence": 30 },
        "world": { "obstacles": [
                     { "type": "circle", "center": [100, 0], "radius": 4 },
                     { "type": "rectangle", "center": [50, 20], "size": [10, 6], "rotation": 0.3 },
                     { "type": "polygon", "vertices": [[0, 0], [10, 0], [10, 10], [0, 10]] } ],
                   "bounds": { "min": [-50, -150], "max": [350, 150] } },
        "state": { "position": [0, -20], "heading": 0, "velocity": [10, 0, 0] },
        "goal": { "position": [300, 0], "radius": 5 }
    });
    check(&spec, "PlanRequest", &example);
    // And the server takes it.
    let req: hybrid_dwa::api::PlanRequest = serde_json::from_value(example).unwrap();
    hybrid_dwa::api::Engine::default().plan(&req).unwrap();
}
