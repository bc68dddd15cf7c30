//! Obstacles in the shapes sensors give, over HTTP as a ground station or a companion computer sends
//! them: an occupancy grid (nav_msgs layout, base64 or an array), a range scan (LaserScan's fields)
//! and a point set, mixed with drawn shapes; each flown through, each bad input refused by name.

use crate::common::{Server, post};
use hybrid_dwa::api::Limits;
use hybrid_dwa::server::Config;
use serde_json::{Value, json};

fn client() -> reqwest::Client {
    reqwest::Client::new()
}

/// The paper vehicle's footprint radius, m (the default).
const RADIUS: f64 = 1.5;

/// A 1 m grid of 100 x 120 cells from (0, -60): a wall two cells thick at x in [40, 42] with a
/// 10 m gap at y in [-5, 5], and unknown (-1) cells in a block east of it. Returns the data and the
/// occupied cells' squares (x0, y0) for an independent check.
fn walled_grid() -> (Vec<i8>, Vec<(f64, f64)>) {
    let (w, h) = (100usize, 120usize);
    let mut data = vec![0i8; w * h];
    let mut occupied = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (i as f64, -60.0 + j as f64);
            if (40.0..42.0).contains(&x) && !(-5.0..5.0).contains(&y) {
                data[j * w + i] = 100;
                occupied.push((x, y));
            } else if (60.0..70.0).contains(&x) && (30.0..40.0).contains(&y) {
                data[j * w + i] = -1;
            }
        }
    }
    (data, occupied)
}

fn base64(bytes: &[i8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u8 as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u8 as u32) << 8
            | *c.get(2).unwrap_or(&0) as u8 as u32;
        for k in 0..4 {
            out.push(if k <= c.len() { A[(n >> (18 - 6 * k)) as usize & 63] as char } else { '=' });
        }
    }
    out
}

fn grid(data: Value) -> Value {
    json!({"type": "occupancy_grid", "origin": [0, -60], "resolution": 1.0, "width": 100, "height": 120, "data": data})
}

fn flight(obstacles: Value) -> Value {
    json!({
        "world": {"obstacles": obstacles, "bounds": {"min": [-10, -70], "max": [110, 70]}},
        "start": {"position": [5, 30]},
        "goal": {"position": [90, -30]},
        "planner": {"mode": "hybrid"},
        "max_time": 120,
    })
}

/// Smallest distance from the trajectory's positions to `squares` (unit squares by corner) and to
/// `points`, measured here, not by the service.
fn clearance(r: &Value, squares: &[(f64, f64)], points: &[[f64; 2]]) -> f64 {
    let mut best = f64::INFINITY;
    for p in r["trajectory"].as_array().unwrap() {
        let (x, y) = (p["position"][0].as_f64().unwrap(), p["position"][1].as_f64().unwrap());
        for &(x0, y0) in squares {
            let dx = (x0 - x).max(x - x0 - 1.0).max(0.0);
            let dy = (y0 - y).max(y - y0 - 1.0).max(0.0);
            best = best.min(dx.hypot(dy));
        }
        for q in points {
            best = best.min((q[0] - x).hypot(q[1] - y));
        }
    }
    best
}

/// The flight reached, its footprint kept off `squares` as measured here, and the service's exact
/// clearance, measured from the same squares, says no more than that.
fn reached_clear_of(r: &Value, squares: &[(f64, f64)]) {
    assert_eq!(r["outcome"], "reached", "{}", r["outcome"]);
    let own = clearance(r, squares, &[]);
    assert!(own > RADIUS, "the footprint came within {own} m of a cell's centre line");
    let reported = r["min_clearance"].as_f64().unwrap();
    assert!(reported > 0.0 && reported <= own - RADIUS + 1e-6, "reported {reported}, measured {}", own - RADIUS);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_occupancy_grid_is_flown_through_its_gap_in_base64_or_as_an_array() {
    let s = Server::default().await;
    let (data, squares) = walled_grid();
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &flight(json!([grid(json!(base64(&data)))]))).await;
    assert_eq!(status, 200, "{r}");
    reached_clear_of(&r, &squares);
    // The wall is in the way: without it the flight is another one.
    let (_, _, free) = post(&client(), &s.url("/v1/simulate"), &flight(json!([]))).await;
    assert_ne!(free["trajectory"], r["trajectory"]);
    // The same cells as a JSON array of ints: the same map, the same flight.
    let array = json!(data.iter().map(|&v| v as i64).collect::<Vec<_>>());
    let (status, _, same) = post(&client(), &s.url("/v1/simulate"), &flight(json!([grid(array)]))).await;
    assert_eq!(status, 200);
    assert_eq!(same["trajectory"], r["trajectory"]);
}

/// The wall alone as a costmap of 0.05 m cells (x in [38, 44], 120 x 2,400 cells), too fine for the
/// clearance field to have a node at every cell corner over the fenced 120 x 140 m (6.7 million,
/// over the cap of 4 million): the field is laid on every fifth corner (0.25 m, the paper vehicle's
/// spacing) and is exact there, and the flight keeps the footprint off the same squares.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_costmap_finer_than_the_field_is_flown_as_exactly() {
    let s = Server::default().await;
    let (coarse, squares) = walled_grid();
    let (w, h) = (120usize, 2400usize);
    let data: Vec<i8> = (0..w * h).map(|k| coarse[(k / w / 20) * 100 + 38 + (k % w) / 20]).collect();
    let fine = json!([{"type": "occupancy_grid", "origin": [38, -60], "resolution": 0.05, "width": w, "height": h,
                       "data": base64(&data)}]);
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &flight(fine)).await;
    assert_eq!(status, 200, "{r}");
    reached_clear_of(&r, &squares);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grid_cells_are_exact_squares_and_unknown_cells_are_free_unless_asked() {
    let s = Server::default().await;
    let (data, _) = walled_grid();
    let plan_at = |position: [f64; 2], unknown: Option<&str>| {
        let mut g = grid(json!(base64(&data)));
        if let Some(u) = unknown {
            g["unknown"] = json!(u);
        }
        let mut f = flight(json!([g]));
        let m = f.as_object_mut().unwrap();
        m.remove("max_time");
        m.insert("state".into(), json!({"position": position}));
        m.remove("start");
        f
    };
    // The wall's face is at x = 40: a footprint centred 1.45 m short of it overlaps, 1.55 m does not.
    let (status, _, r) = post(&client(), &s.url("/v1/plan"), &plan_at([38.55, 20.0], None)).await;
    assert_eq!((status, r["error"]["field"].as_str()), (400, Some("state.position")), "{r}");
    let (status, _, r) = post(&client(), &s.url("/v1/plan"), &plan_at([38.45, 20.0], None)).await;
    assert_eq!(status, 200, "{r}");
    // Unknown cells: free by default, an obstacle when the grid says so.
    let (status, _, r) = post(&client(), &s.url("/v1/plan"), &plan_at([65.0, 35.0], None)).await;
    assert_eq!(status, 200, "{r}");
    let (status, _, r) = post(&client(), &s.url("/v1/plan"), &plan_at([65.0, 35.0], Some("obstacle"))).await;
    assert_eq!((status, r["error"]["field"].as_str()), (400, Some("state.position")), "{r}");
    // A threshold above every cell: nothing is occupied.
    let mut body = plan_at([38.55, 20.0], None);
    body["world"]["obstacles"][0]["occupied_threshold"] = json!(100);
    body["world"]["obstacles"][0]["data"] =
        json!(base64(&data.iter().map(|&v| if v == 100 { 99 } else { v }).collect::<Vec<_>>()));
    assert_eq!(post(&client(), &s.url("/v1/plan"), &body).await.0, 200);
}

/// A wall of returns across the way: 181 rays over 180 degrees from a sensor at (30, 0) facing
/// north, each reaching the line x = 50 except through a gap; the rest of the scan sees nothing.
fn wall_scan() -> (Value, Vec<[f64; 2]>) {
    let (origin, n) = ([30.0, 0.0], 181);
    let (angle_min, inc) = (-std::f64::consts::FRAC_PI_2, std::f64::consts::PI / 180.0);
    let mut ranges = Vec::new();
    let mut points = Vec::new();
    for k in 0..n {
        let a: f64 = angle_min + k as f64 * inc;
        let r = 20.0 / a.cos();
        let y = origin[1] + r * a.sin();
        if a.cos() > 0.2 && r < 60.0 && !(-6.0..6.0).contains(&y) {
            ranges.push(json!(r));
            points.push([origin[0] + r * a.cos(), y]);
        } else {
            ranges.push(Value::Null);
        }
    }
    let scan = json!({"type": "scan", "origin": origin, "heading": 0.0, "angle_min": angle_min, "angle_increment": inc, "ranges": ranges, "range_max": 60.0});
    (scan, points)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scan_and_a_point_set_are_flown_around_mixed_with_drawn_shapes() {
    let s = Server::default().await;
    let (scan, returns) = wall_scan();
    assert!(returns.len() > 40, "{} returns", returns.len());
    // A drawn post beside the scan's gap, and a point cloud of a second wall farther on.
    let cloud: Vec<[f64; 2]> =
        (0..400).map(|k| [75.0, -70.0 + k as f64 * 0.25]).filter(|p| !(-40.0..-28.0).contains(&p[1])).collect();
    let obstacles =
        json!([scan, {"type": "circle", "center": [50, 10], "radius": 2}, {"type": "points", "points": cloud}]);
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &flight(obstacles)).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached", "{}", r["outcome"]);
    let mut all = returns.clone();
    all.extend(&cloud);
    let own = clearance(&r, &[], &all);
    assert!(own > RADIUS, "the footprint's centre came within {own} m of a return");
    // A footprint over a return is refused at the start.
    let mut body = flight(json!([{"type": "points", "points": [[5.5, 30.0]]}]));
    assert_eq!(post(&client(), &s.url("/v1/simulate"), &body).await.2["error"]["field"], "start.position");
    body["world"]["obstacles"][0]["points"] = json!([[5.0, 31.6]]);
    assert_eq!(post(&client(), &s.url("/v1/simulate"), &body).await.0, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_sensed_input_gets_a_400_naming_the_field() {
    let s = Server::default().await;
    let (data, _) = walled_grid();
    let with = |obstacle: Value| flight(json!([{"type": "circle", "center": [50, 50], "radius": 1}, obstacle]));
    let g = grid(json!(base64(&data)));
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut o = g.clone();
        f(&mut o);
        with(o)
    };
    let (scan, _) = wall_scan();
    let scan_with = |f: &dyn Fn(&mut Value)| {
        let mut o = scan.clone();
        f(&mut o);
        with(o)
    };
    let cases: Vec<(&str, Value, &str)> = vec![
        ("data not width * height", edit(&|o| o["width"] = json!(99)), "world.obstacles.1.data"),
        ("bad base64", edit(&|o| o["data"] = json!("AAAA*AAA")), "world.obstacles.1.data"),
        ("an int out of int8", edit(&|o| o["data"] = json!([0, 300])), "world.obstacles.1.data.1"),
        ("a cell above 100", edit(&|o| o["data"] = json!(base64(&[120; 12000]))), "world.obstacles.1.data.0"),
        ("zero resolution", edit(&|o| o["resolution"] = json!(0)), "world.obstacles.1.resolution"),
        ("negative resolution", edit(&|o| o["resolution"] = json!(-0.05)), "world.obstacles.1.resolution"),
        (
            "zero width",
            edit(&|o| {
                o["width"] = json!(0);
                o["data"] = json!("");
            }),
            "world.obstacles.1.width",
        ),
        ("threshold over 100", edit(&|o| o["occupied_threshold"] = json!(101)), "world.obstacles.1.occupied_threshold"),
        ("unknown unknown", edit(&|o| o["unknown"] = json!("maybe")), "world.obstacles.1.unknown"),
        ("a grid past the bounds", edit(&|o| o["origin"] = json!([20, -60])), "world.obstacles.1"),
        ("a moving grid", edit(&|o| o["velocity"] = json!([1, 0])), "world.obstacles.1.velocity"),
        ("a range of the wrong type", scan_with(&|o| o["ranges"][3] = json!("far")), "world.obstacles.1.ranges.3"),
        ("range_max under range_min", scan_with(&|o| o["range_min"] = json!(70)), "world.obstacles.1.range_max"),
        (
            "a non-finite angle",
            scan_with(&|o| o["angle_increment"] = json!(1e300)),
            "world.obstacles.1.angle_increment",
        ),
        (
            "a point of three numbers",
            with(json!({"type": "points", "points": [[1, 2], [1, 2, 3]]})),
            "world.obstacles.1.points.1",
        ),
        (
            "a huge point",
            with(json!({"type": "points", "points": [[1, 2], [1e300, 2]]})),
            "world.obstacles.1.points.1.0",
        ),
    ];
    for (what, body, field) in cases {
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &body).await;
        assert_eq!(status, 400, "{what}: {r}");
        assert_eq!(r["error"]["field"], field, "{what}: {r}");
    }
    // A range JSON can write but f64 cannot hold.
    let text = serde_json::to_string(&with(scan.clone())).unwrap().replacen("null", "1e999", 1);
    let r = client()
        .post(s.url("/v1/simulate"))
        .header("content-type", "application/json")
        .body(text)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 400);
    let v: Value = r.json().await.unwrap();
    assert!(v["error"]["field"].as_str().unwrap().starts_with("world.obstacles.1.ranges."), "{v}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sensed_obstacles_have_caps_of_their_own() {
    let limits = Limits { max_grid_cells: 10_000, max_scan_rays: 100, max_points: 50, ..Limits::default() };
    let s = Server::start(limits, Config::default()).await;
    let (data, _) = walled_grid();
    let (scan, _) = wall_scan();
    let points: Vec<[f64; 2]> = (0..51).map(|k| [80.0, k as f64]).collect();
    for (what, obstacles) in [
        ("12000 cells", json!([grid(json!(base64(&data)))])),
        ("181 rays", json!([scan])),
        ("51 points", json!([{"type": "points", "points": points}])),
        (
            "two point sets of 30",
            json!([{"type": "points", "points": &points[..30]}, {"type": "points", "points": &points[21..]}]),
        ),
    ] {
        let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &flight(obstacles)).await;
        assert_eq!((status, r["error"]["field"].as_str()), (413, Some("world.obstacles")), "{what}: {r}");
    }
    let (status, _, r) =
        post(&client(), &s.url("/v1/simulate"), &flight(json!([{"type": "points", "points": &points[..50]}]))).await;
    assert_eq!(status, 200, "{r}");
}

/// A flight with a lidar on board (`vehicle.sensor`): the planner knows only the returns seen so
/// far, the referee knows the true grid. The flight still passes the gap clear of every cell, and
/// the reply says what was seen and when.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flight_with_a_range_sensor_plans_on_what_it_has_seen() {
    let s = Server::default().await;
    let (data, squares) = walled_grid();
    let mut body = flight(json!([grid(json!(base64(&data)))]));
    body["vehicle"] = json!({"sensor": {"fov": 270f64.to_radians(), "range": 40.0, "rays": 270}});
    // Its maps are rebuilt every cycle, so its cycles are capped (see below): a minute is plenty.
    body["max_time"] = json!(60);
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &body).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached", "{}", r["outcome"]);
    assert!(clearance(&r, &squares, &[]) > RADIUS);
    let points = r["seen"]["points"].as_array().unwrap();
    let t: Vec<f64> = r["seen"]["t"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
    assert_eq!(points.len(), t.len());
    assert!(points.len() > 50, "{} returns", points.len());
    assert!(
        t.windows(2).all(|w| w[0] <= w[1]) && t[0] == 0.0 && *t.last().unwrap() > 0.0,
        "seen as the flight went on"
    );
    // Every return lies on an occupied cell's surface (within the tracer's millimetre).
    for p in points {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        let d = squares
            .iter()
            .map(|&(x0, y0)| (x0 - x).max(x - x0 - 1.0).max(0.0).hypot((y0 - y).max(y - y0 - 1.0).max(0.0)))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 2e-3, "a return at ({x}, {y}) is {d} m off every cell");
    }
    // Handed the whole map, the same vehicle flies another flight.
    let (_, _, whole) = post(&client(), &s.url("/v1/simulate"), &flight(json!([grid(json!(base64(&data)))]))).await;
    assert!(whole.get("seen").is_none());
    assert_ne!(whole["trajectory"], r["trajectory"]);
    // A sensed flight rebuilds its maps every cycle: one that could take too long is refused first.
    let mut long = body.clone();
    long["max_time"] = json!(900);
    long["planner"]["dt"] = json!(0.05);
    let (status, _, e) = post(&client(), &s.url("/v1/simulate"), &long).await;
    assert_eq!((status, e["error"]["field"].as_str()), (413, Some("vehicle.sensor")), "{e}");
    // A sensor that cannot be built is refused by name.
    for (field, sensor) in [
        ("vehicle.sensor.fov", json!({"fov": 7.0, "range": 30, "rays": 10})),
        ("vehicle.sensor.range", json!({"fov": 3.0, "range": 0, "rays": 10})),
        ("vehicle.sensor.rays", json!({"fov": 3.0, "range": 30, "rays": 0})),
    ] {
        body["vehicle"]["sensor"] = sensor;
        let (status, _, e) = post(&client(), &s.url("/v1/simulate"), &body).await;
        assert_eq!((status, e["error"]["field"].as_str()), (400, Some(field)), "{e}");
    }
}

/// `vehicle.margin`: a hard keep-out beyond the footprint. The flight through the grid's gap keeps
/// at least that much clearance all along (clearances are still reported from the footprint),
/// where without it the vehicle passes nearer.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_margin_is_kept_all_along_a_flight() {
    let s = Server::default().await;
    let (data, squares) = walled_grid();
    let body = flight(json!([grid(json!(base64(&data)))]));
    let (_, _, free) = post(&client(), &s.url("/v1/simulate"), &body).await;
    let near = free["min_clearance"].as_f64().unwrap();
    let margin = 2.0;
    assert!(near < margin, "without a margin the flight passes {near} m from the wall");
    let mut kept = body.clone();
    kept["vehicle"] = json!({"margin": margin});
    let (status, _, r) = post(&client(), &s.url("/v1/simulate"), &kept).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "reached", "{}", r["outcome"]);
    let reported = r["min_clearance"].as_f64().unwrap();
    assert!(reported >= margin - 1e-6, "the flight came within {reported} m, inside its {margin} m margin");
    assert!(clearance(&r, &squares, &[]) - RADIUS >= margin - 1e-6);
    kept["vehicle"]["margin"] = json!(-1);
    let (status, _, e) = post(&client(), &s.url("/v1/simulate"), &kept).await;
    assert_eq!((status, e["error"]["field"].as_str()), (400, Some("vehicle.margin")), "{e}");
}

/// A station that sends its drawn map and fence with a new scan each cycle: the service holds the
/// drawn share (one map more in its cache, hit on each later cycle) and adds only the scan, and the
/// plan it answers is the one a service that never saw the map gives, to the bit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_new_scan_on_a_held_drawn_map_plans_as_a_fresh_map_does() {
    let (held, fresh) = (Server::default().await, Server::default().await);
    let (scan, _) = wall_scan();
    let plan = |scan: &Value| {
        json!({
            "world": {
                "obstacles": [scan, {"type": "circle", "center": [50, 10], "radius": 2},
                              {"type": "rectangle", "center": [20, -30], "size": [8, 3], "rotation": 0.4}],
                "bounds": {"min": [-20, -80], "max": [140, 80]}
            },
            "state": {"position": [5, 0], "heading": 0.3, "velocity": [6, 0.5, 0]},
            "goal": {"position": [120, 0], "radius": 3}
        })
    };
    // The wall seen from a little nearer on the next cycle: every range 0.4 m shorter.
    let mut nearer = scan.clone();
    for r in nearer["ranges"].as_array_mut().unwrap() {
        if let Some(v) = r.as_f64() {
            *r = json!(v - 0.4);
        }
    }
    let metric = |text: &str, name: &str| -> f64 {
        text.lines().find_map(|l| l.strip_prefix(name)?.trim().parse().ok()).expect(name)
    };
    let (status, _, _) = post(&client(), &held.url("/v1/plan"), &plan(&scan)).await;
    assert_eq!(status, 200);
    let (status, _, again) = post(&client(), &held.url("/v1/plan"), &plan(&nearer)).await;
    assert_eq!(status, 200, "{again}");
    let (status, _, first) = post(&client(), &fresh.url("/v1/plan"), &plan(&nearer)).await;
    assert_eq!(status, 200, "{first}");
    for key in ["command", "status", "score", "predicted", "candidates"] {
        assert_eq!(again[key], first[key], "{key} differs on the held drawn map");
    }
    let metrics = client().get(held.url("/metrics")).send().await.unwrap().text().await.unwrap();
    // Two maps with their scans and the drawn one they share; its one hit is the second cycle's.
    assert_eq!(metric(&metrics, "hdwa_map_cache_entries"), 3.0, "{metrics}");
    assert_eq!(metric(&metrics, "hdwa_map_cache_misses_total"), 3.0, "{metrics}");
}
