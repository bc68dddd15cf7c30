//! A ground station's map over HTTP: an origin in latitude and longitude, positions given in
//! degrees, no-fly zones and a fly-inside fence as GeoJSON, and the replies read back in degrees.
//! The test converts with its own flat-earth formulas (WGS84 radii of curvature at the origin,
//! good to centimetres over a few hundred metres), not the service's.

use crate::common::{Server, post};
use serde_json::{Value, json};

const ORIGIN: [f64; 2] = [-41.2865, 174.7762];
/// Ours, not the service's: the radii of curvature at the origin.
fn radii() -> (f64, f64) {
    let (a, f) = (6_378_137.0, 1.0 / 298.257_223_563);
    let e2 = f * (2.0 - f);
    let s2 = ORIGIN[0].to_radians().sin().powi(2);
    let meridian = a * (1.0 - e2) / (1.0 - e2 * s2).powf(1.5);
    let normal = a / (1.0 - e2 * s2).sqrt();
    (meridian, normal * ORIGIN[0].to_radians().cos())
}

/// Degrees `[lat, lon]` of local metres `[north, east]`.
fn degrees(p: [f64; 2]) -> [f64; 2] {
    let (m, n) = radii();
    [ORIGIN[0] + (p[0] / m).to_degrees(), ORIGIN[1] + (p[1] / n).to_degrees()]
}

fn metres(lat: f64, lon: f64) -> [f64; 2] {
    let (m, n) = radii();
    [(lat - ORIGIN[0]).to_radians() * m, (lon - ORIGIN[1]).to_radians() * n]
}

fn at(p: [f64; 2]) -> Value {
    let [lat, lon] = degrees(p);
    json!({"lat": lat, "lon": lon})
}

/// A closed GeoJSON ring, [lon, lat], of local vertices.
fn ring(vertices: &[[f64; 2]]) -> Value {
    let mut r: Vec<Value> = vertices.iter().map(|p| json!([degrees(*p)[1], degrees(*p)[0]])).collect();
    r.push(r[0].clone());
    Value::Array(r)
}

fn square(c: [f64; 2], h: f64) -> Vec<[f64; 2]> {
    vec![[c[0] - h, c[1] - h], [c[0] + h, c[1] - h], [c[0] + h, c[1] + h], [c[0] - h, c[1] + h]]
}

const FENCE: [[f64; 2]; 6] =
    [[-50.0, -80.0], [-60.0, 150.0], [120.0, 260.0], [420.0, 200.0], [460.0, -40.0], [200.0, -120.0]];
const TRIANGLE: [[f64; 2]; 3] = [[80.0, -90.0], [130.0, -90.0], [110.0, -30.0]];
const POST: ([f64; 2], f64) = ([300.0, 170.0], 25.0);

/// A zone with a hole across the straight line, a post by the goal, a triangle to the south, and
/// the fence around them all.
fn geojson() -> Value {
    json!({
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {"kind": "inclusion", "name": "field"},
             "geometry": {"type": "Polygon", "coordinates": [ring(&FENCE)]}},
            {"type": "Feature", "properties": {"name": "barn"},
             "geometry": {"type": "Polygon", "coordinates": [ring(&square([200.0, 60.0], 50.0)), ring(&square([200.0, 60.0], 15.0))]}},
            {"type": "Feature", "properties": {"radius": POST.1},
             "geometry": {"type": "Point", "coordinates": [degrees(POST.0)[1], degrees(POST.0)[0]]}},
            {"type": "Feature", "properties": null,
             "geometry": {"type": "MultiPolygon", "coordinates": [[ring(&TRIANGLE)]]}}
        ]
    })
}

fn request() -> Value {
    json!({
        "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
        "world": {"geojson": geojson()},
        "start": {"position": at([0.0, 0.0]), "heading": 0.3},
        "goal": {"position": at([380.0, 100.0]), "radius": 3.0},
        "max_time": 200.0
    })
}

fn contains(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
            inside = !inside;
        }
    }
    inside
}

fn edge_distance(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    (0..poly.len())
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
            let t = (((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / (ux * ux + uy * uy)).clamp(0.0, 1.0);
            (a[0] + t * ux - p[0]).hypot(a[1] + t * uy - p[1])
        })
        .fold(f64::INFINITY, f64::min)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flight_given_in_degrees_keeps_out_of_the_zones_and_inside_the_fence() {
    let s = Server::default().await;
    let (status, _, r) = post(&reqwest::Client::new(), &s.url("/v1/simulate"), &request()).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached", "{}", r["outcome"]);
    assert!(r["min_clearance"].as_f64().unwrap() > 0.0);
    let radius = 1.5 - 0.05;
    let (hole, body) = (square([200.0, 60.0], 15.0), square([200.0, 60.0], 50.0));
    let trajectory = r["trajectory"].as_array().unwrap();
    for p in trajectory {
        let xy = [p["position"][0].as_f64().unwrap(), p["position"][1].as_f64().unwrap()];
        let ours = metres(p["lat"].as_f64().unwrap(), p["lon"].as_f64().unwrap());
        assert!((ours[0] - xy[0]).hypot(ours[1] - xy[1]) < 0.05, "{xy:?} is {ours:?} by its lat and lon");
        assert!(contains(&FENCE, xy) && edge_distance(&FENCE, xy) >= radius, "{xy:?} at the fence");
        let in_barn = contains(&body, xy) && !contains(&hole, xy);
        assert!(
            !in_barn && edge_distance(&body, xy) >= radius && edge_distance(&hole, xy) >= radius,
            "{xy:?} at the barn"
        );
        assert!(!contains(&TRIANGLE, xy) && edge_distance(&TRIANGLE, xy) >= radius, "{xy:?} at the triangle");
        assert!((xy[0] - POST.0[0]).hypot(xy[1] - POST.0[1]) >= POST.1 + radius, "{xy:?} at the post");
    }
    let last = trajectory.last().unwrap();
    let end = metres(last["lat"].as_f64().unwrap(), last["lon"].as_f64().unwrap());
    assert!((end[0] - 380.0).hypot(end[1] - 100.0) < 3.0 + 0.1, "ends at {end:?}");
}

/// A field's boundary as a surveyed fence gives it: 400 vertices, wavy, 600 m across. Its field is
/// built from its edges, so the work is the perimeter's, not its box's times its vertex count
/// (which was past the build cap); the flight keeps inside it and off the zones.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fence_of_hundreds_of_vertices_is_flown_inside() {
    let s = Server::default().await;
    let fence: Vec<[f64; 2]> = (0..400)
        .map(|k| {
            let a = k as f64 / 400.0 * std::f64::consts::TAU;
            let r = 300.0 + 12.0 * (9.0 * a).sin();
            [200.0 + r * a.cos(), 70.0 + r * a.sin()]
        })
        .collect();
    let mut request = request();
    request["world"]["geojson"]["features"][0]["geometry"]["coordinates"] = json!([ring(&fence)]);
    let (status, _, r) = post(&reqwest::Client::new(), &s.url("/v1/simulate"), &request).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached", "{}", r["outcome"]);
    for p in r["trajectory"].as_array().unwrap() {
        let xy = [p["position"][0].as_f64().unwrap(), p["position"][1].as_f64().unwrap()];
        assert!(contains(&fence, xy) && edge_distance(&fence, xy) >= 1.45, "{xy:?} at the fence");
        assert!(!contains(&TRIANGLE, xy), "{xy:?} in the triangle");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_hole_is_free_and_a_plan_answers_in_degrees_too() {
    let s = Server::default().await;
    let plan = |position: [f64; 2]| {
        json!({
            "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
            "world": {"geojson": geojson()},
            "state": {"position": at(position)},
            "goal": {"position": at([380.0, 100.0])}
        })
    };
    let client = reqwest::Client::new();
    let (status, _, r) = post(&client, &s.url("/v1/plan"), &plan([200.0, 60.0])).await;
    assert_eq!(status, 200, "in the barn's hole: {r}");
    for p in r["predicted"].as_array().unwrap() {
        let ours = metres(p["lat"].as_f64().unwrap(), p["lon"].as_f64().unwrap());
        assert!((ours[0] - p["position"][0].as_f64().unwrap()).abs() < 0.05);
        assert!((ours[1] - p["position"][1].as_f64().unwrap()).abs() < 0.05);
    }
    let (status, _, r) = post(&client, &s.url("/v1/plan"), &plan([200.0, 100.0])).await;
    assert_eq!((status, r["error"]["field"].as_str()), (400, Some("state.position")), "in the barn: {r}");
    let (status, _, r) = post(&client, &s.url("/v1/plan"), &plan([480.0, 0.0])).await;
    assert_eq!((status, r["error"]["field"].as_str()), (400, Some("state.position")), "outside the fence: {r}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_geography_gets_a_400_naming_the_path() {
    let s = Server::default().await;
    let client = reqwest::Client::new();
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut r = request();
        edit(&mut r);
        r
    };
    let bowtie = json!([[174.77, -41.28], [174.78, -41.28], [174.77, -41.285], [174.78, -41.285], [174.77, -41.28]]);
    let cases: Vec<(Value, &str)> = vec![
        (
            with(&|r| {
                r["world"]["geojson"]["features"][2]["geometry"] =
                    json!({"type": "Polygon", "coordinates": [bowtie.clone()]})
            }),
            "world.geojson.features.2.geometry.coordinates.0",
        ),
        (
            with(&|r| {
                r["world"]["geojson"]["features"][3]["geometry"]["coordinates"][0][0]
                    .as_array_mut()
                    .unwrap()
                    .pop()
                    .map(drop)
                    .unwrap()
            }),
            "world.geojson.features.3.geometry.coordinates.0.0",
        ),
        (
            with(&|r| r["world"]["geojson"]["features"][1]["geometry"]["coordinates"][0][2] = json!([174.77, 95.0])),
            "world.geojson.features.1.geometry.coordinates.0.2.1",
        ),
        (
            with(&|r| r["world"]["geojson"]["features"][2]["properties"] = json!({})),
            "world.geojson.features.2.properties.radius",
        ),
        (
            with(&|r| r["world"]["geojson"]["features"][0]["geometry"]["type"] = json!("LineString")),
            "world.geojson.features.0.geometry.type",
        ),
        (with(&|r| r["goal"]["position"]["lat"] = json!(-91.0)), "goal.position.lat"),
        (with(&|r| r["origin"]["lon"] = json!(181.0)), "origin.lon"),
        (with(&|r| drop(r.as_object_mut().unwrap().remove("origin"))), "world.geojson"),
        (
            with(&|r| {
                r.as_object_mut().unwrap().remove("origin");
                r["world"] = json!({});
            }),
            "goal.position",
        ),
        (with(&|r| r["goal"]["position"] = json!({"lat": ORIGIN[0] + 2.0, "lon": ORIGIN[1]})), "goal.position"),
    ];
    for (body, field) in cases {
        let (status, _, r) = post(&client, &s.url("/v1/simulate"), &body).await;
        assert_eq!((status, r["error"]["field"].as_str()), (400, Some(field)), "{r}");
    }
}

/// What a station and an autopilot report, as they report it: a velocity in the world frame, a
/// vehicle by its airframe, a speed limit below the default transition speed, and a command's
/// validity.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_station_may_speak_in_its_own_terms() {
    let s = Server::default().await;
    let client = reqwest::Client::new();
    let plan = |state: Value| json!({"world": {}, "state": state, "goal": {"position": [0, 200]}, "stamp": 1.8e9});
    // Heading east at 10 m/s: [10, 0, 0] in the body frame is [0, 10, 0] north-east-omega.
    let body = json!({"position": [0, 0], "heading": std::f64::consts::FRAC_PI_2, "velocity": [10, 0, 0.05]});
    let world = json!({"position": [0, 0], "heading": std::f64::consts::FRAC_PI_2, "velocity_ned": [0, 10, 0.05]});
    let (status, _, a) = post(&client, &s.url("/v1/plan"), &plan(body)).await;
    let (_, _, b) = post(&client, &s.url("/v1/plan"), &plan(world)).await;
    assert_eq!(status, 200, "{a}");
    for (p, q) in a["predicted"].as_array().unwrap().iter().zip(b["predicted"].as_array().unwrap()) {
        for k in 0..2 {
            assert!((p["position"][k].as_f64().unwrap() - q["position"][k].as_f64().unwrap()).abs() < 1e-9);
        }
    }
    // The command holds one control period past the state it answers.
    assert!((a["valid_until"].as_f64().unwrap() - (1.8e9 + 0.2)).abs() < 1e-6, "{}", a["valid_until"]);
    let both = json!({"position": [0, 0], "velocity": [1, 0, 0], "velocity_ned": [1, 0, 0]});
    let (status, _, r) = post(&client, &s.url("/v1/plan"), &plan(both)).await;
    assert_eq!((status, r["error"]["field"].as_str()), (400, Some("state")), "{r}");
    // A quadrotor by its preset, slowed below the default transition speed: flies and keeps to it.
    for vehicle in [json!({"preset": "quadrotor"}), json!({"preset": "quadrotor", "vx_max": 8}), json!({"vx_max": 12})]
    {
        let body = json!({"vehicle": vehicle, "world": {}, "start": {"position": [0, 0]}, "goal": {"position": [150, 40]}, "max_time": 120});
        let (status, _, r) = post(&client, &s.url("/v1/simulate"), &body).await;
        assert_eq!((status, &r["outcome"]), (200, &json!("reached")), "{vehicle}: {r}");
        let top = vehicle["vx_max"].as_f64().unwrap_or(15.0);
        let fastest =
            r["trajectory"].as_array().unwrap().iter().map(|p| p["velocity"][0].as_f64().unwrap()).fold(0.0, f64::max);
        assert!(fastest <= top + 1e-6, "{vehicle}: vx reached {fastest}");
    }
    let (status, _, r) = post(&client, &s.url("/v1/simulate"), &json!({"vehicle": {"preset": "jet"}, "world": {}, "start": {"position": [0, 0]}, "goal": {"position": [50, 0]}})).await;
    assert_eq!((status, r["error"]["field"].as_str()), (400, Some("vehicle.preset")), "{r}");
}

/// A multicopter's speed limit is a norm: a quadrotor limited to 12 m/s flies a diagonal at 12 m/s,
/// where per-axis limits of 12 let it fly 12 forward and 12 sideways at once, 17 m/s.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_speed_limit_is_a_norm_on_the_diagonal() {
    let s = Server::default().await;
    let client = reqwest::Client::new();
    let per_axis = json!({"vx_max": 12, "vx_min": -12, "vy_max": 12, "ax_max": 5, "ay_max": 5, "transition_speed": 12,
        "omega_max": 1.5, "omega_dot_max": 3.0, "radius": 0.5, "tau_x": 0.5, "tau_y": 0.5, "tau_omega": 0.2});
    let mut normed = per_axis.clone();
    normed["speed_max"] = json!(12);
    let flights = [
        (json!({"preset": "quadrotor", "vx_max": 12}), Some(12.0)),
        (normed, Some(12.0)),
        (json!({"speed_max": 9}), Some(9.0)),
        (per_axis, None),
    ];
    for (vehicle, norm) in flights {
        // Heading north, the goal north-east: the holonomic planner holds the heading and flies
        // the diagonal on both axes.
        for mode in ["holonomic", "hybrid"] {
            let body = json!({"vehicle": vehicle, "planner": {"mode": mode}, "world": {}, "start": {"position": [0, 0]},
                "goal": {"position": [300, 300]}, "max_time": 120});
            let (status, _, r) = post(&client, &s.url("/v1/simulate"), &body).await;
            assert_eq!((status, &r["outcome"]), (200, &json!("reached")), "{vehicle} {mode}: {r}");
            let top = r["stats"]["max_speed"].as_f64().unwrap();
            let fastest = r["trajectory"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["velocity"][0].as_f64().unwrap().hypot(p["velocity"][1].as_f64().unwrap()))
                .fold(0.0, f64::max);
            assert!((fastest - top).abs() < 1e-9, "{vehicle} {mode}: stats {top}, trajectory {fastest}");
            match norm {
                Some(limit) => assert!(top <= limit && top > 0.9 * limit, "{vehicle} {mode}: {top} m/s"),
                None if mode == "holonomic" => assert!(top > 15.0, "per axis the diagonal flew only {top} m/s"),
                None => {}
            }
        }
    }
    for (vehicle, field) in [
        (json!({"speed_max": 0}), "vehicle.speed_max"),
        (json!({"speed_max": "fast"}), "vehicle.speed_max"),
        (json!({"speed_max": 10, "model": "state_space"}), "vehicle.speed_max"),
    ] {
        let body =
            json!({"vehicle": vehicle, "world": {}, "start": {"position": [0, 0]}, "goal": {"position": [50, 0]}});
        let (status, _, r) = post(&client, &s.url("/v1/simulate"), &body).await;
        assert_eq!((status, r["error"]["field"].as_str()), (400, Some(field)), "{vehicle}: {r}");
    }
}
