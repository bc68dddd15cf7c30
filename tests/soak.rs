//! Soak: the real `hdwa serve` under mixed HTTP and zenoh load for `HDWA_SOAK_SECS` seconds (60 by
//! default; `.ci/run` runs 120), every loop closed (each client waits for its answer before the
//! next request). Asserted: every answer is the expected one, and neither the server's resident
//! memory nor the p99 latency of /v1/plan grows from the early part of the run to the late part.
//!
//! The load, on loopback: two HTTP clients planning (eight worlds in turn, so the map cache fills
//! and then only hits), one HTTP client mixing short simulations with bad requests, one zenoh
//! client querying `plan`, and a ground station streaming four vehicles at 10 Hz.

mod common;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::zenoh::{free_port, payload, zconfig};
use serde_json::{Value, json};

fn rss_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("Linux /proc");
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).expect("VmRSS");
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// The aligned scenario's plan request in world `w` of 8 (a post moved along the route).
fn plan_body(w: usize, i: u64) -> Value {
    let mut v = common::plan_request("aligned");
    v["world"]["obstacles"]
        .as_array_mut()
        .unwrap()
        .push(json!({"type": "circle", "center": [40.0 + 10.0 * w as f64, 30.0], "radius": 1.0}));
    v["state"]["position"][1] = json!(v["state"]["position"][1].as_f64().unwrap() + (i % 5) as f64 * 0.1);
    v
}

fn p99(mut xs: Vec<f64>) -> f64 {
    assert!(!xs.is_empty());
    xs.sort_by(f64::total_cmp);
    xs[((xs.len() as f64 * 0.99) as usize).min(xs.len() - 1)]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hours_in_minutes_memory_and_latency_stay_flat() {
    let secs: u64 = std::env::var("HDWA_SOAK_SECS").ok().and_then(|s| s.parse().ok()).unwrap_or(60);
    let port = free_port();
    let listen = format!("tcp/127.0.0.1:{port}");
    let (child, base) =
        common::spawn_hdwa(&["serve", "--http", "127.0.0.1:0", "--zenoh-listen", &listen, "--zenoh-prefix", "soak"]);
    let child = Arc::new(Mutex::new(child));
    let pid = child.lock().unwrap().id();
    let stop = Arc::new(AtomicBool::new(false));
    let began = Instant::now();
    let failures = Arc::new(AtomicU64::new(0));
    let latencies: Arc<Mutex<Vec<(f64, f64)>>> = Arc::default();
    let mut tasks = Vec::new();

    let http = reqwest::Client::builder().timeout(Duration::from_secs(30)).build().unwrap();
    for client in 0..2u64 {
        let (http, base, stop, lat, fail) =
            (http.clone(), base.clone(), stop.clone(), latencies.clone(), failures.clone());
        tasks.push(tokio::spawn(async move {
            let mut i = client;
            while !stop.load(Ordering::Relaxed) {
                let t0 = Instant::now();
                let r = http.post(format!("{base}/v1/plan")).json(&plan_body((i % 8) as usize, i)).send().await;
                let ok = matches!(&r, Ok(r) if r.status() == 200);
                if ok {
                    lat.lock()
                        .unwrap()
                        .push((t0.duration_since(began).as_secs_f64(), t0.elapsed().as_secs_f64() * 1e3));
                } else {
                    fail.fetch_add(1, Ordering::Relaxed);
                }
                i += 2;
            }
        }));
    }
    {
        let (http, base, stop, fail) = (http.clone(), base.clone(), stop.clone(), failures.clone());
        tasks.push(tokio::spawn(async move {
            let mut sim = common::scenario("aligned");
            sim["max_time"] = json!(3.0);
            let bad = json!({"planner": {"dt": -1}, "state": {"position": [0, 0]}});
            let mut i = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let (body, want) = if i.is_multiple_of(2) { (&sim, 200) } else { (&bad, 400) };
                let r = http.post(format!("{base}/v1/simulate")).json(body).send().await;
                if !matches!(&r, Ok(r) if r.status() == want) {
                    fail.fetch_add(1, Ordering::Relaxed);
                }
                i += 1;
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }));
    }
    let session = zenoh::open(zconfig(&[], &[port])).await.unwrap();
    {
        let (session, stop, fail) = (session.clone(), stop.clone(), failures.clone());
        tasks.push(tokio::spawn(async move {
            let body = plan_body(0, 0).to_string();
            while !stop.load(Ordering::Relaxed) {
                let replies =
                    session.get("soak/plan").payload(body.clone()).timeout(Duration::from_secs(20)).await.unwrap();
                match replies.recv_async().await {
                    Ok(r) if r.result().is_ok() => {}
                    _ => {
                        fail.fetch_add(1, Ordering::Relaxed);
                        tokio::time::sleep(Duration::from_millis(200)).await;
                    }
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }));
    }
    let commands = session.declare_subscriber("soak/vehicle/*/command").await.unwrap();
    let answered = Arc::new(AtomicU64::new(0));
    {
        let answered = answered.clone();
        tasks.push(tokio::spawn(async move {
            while let Ok(s) = commands.recv_async().await {
                assert!(payload(&s)["command"].is_array());
                answered.fetch_add(1, Ordering::Relaxed);
            }
        }));
    }
    {
        let (session, stop) = (session.clone(), stop.clone());
        tasks.push(tokio::spawn(async move {
            let req = hybrid_dwa::scenarios::by_name("aligned").unwrap().request;
            let mut tick = tokio::time::interval(Duration::from_millis(100));
            for seq in 0u64.. {
                tick.tick().await;
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                for v in 0..4 {
                    // Side by side, 20 m apart: each is planned among the others.
                    let mut state = req.start;
                    state.position[1] += 20.0 * v as f64;
                    let mut m = json!({ "seq": seq, "state": state });
                    if seq % 50 == 0 {
                        m["world"] = json!(req.world);
                        m["goal"] = json!(req.goal);
                    }
                    session.put(format!("soak/vehicle/uav{v}/state"), m.to_string()).await.unwrap();
                }
            }
        }));
    }

    // Resident memory every 2 s, until the end.
    let mut rss: Vec<(f64, u64)> = Vec::new();
    while began.elapsed() < Duration::from_secs(secs) {
        tokio::time::sleep(Duration::from_secs(2)).await;
        rss.push((began.elapsed().as_secs_f64(), rss_kib(pid)));
    }
    stop.store(true, Ordering::Relaxed);
    for t in tasks {
        t.abort();
    }
    let _ = std::process::Command::new("sh").args(["-c", &format!("kill -TERM {pid}")]).status();
    let _ = child.lock().unwrap().wait();

    // Early: the second fifth of the run (the first warms the caches); late: the last fifth.
    let total = secs as f64;
    let window = |from: f64, to: f64| move |t: f64| t >= from * total && t < to * total;
    let (early, late) = (window(0.2, 0.4), window(0.8, 1.01));
    let rss_in = |w: &dyn Fn(f64) -> bool| rss.iter().filter(|(t, _)| w(*t)).map(|r| r.1).max().unwrap();
    let lat = latencies.lock().unwrap().clone();
    let p99_in = |w: &dyn Fn(f64) -> bool| p99(lat.iter().filter(|(t, _)| w(*t)).map(|l| l.1).collect());
    let (rss_early, rss_late) = (rss_in(&early), rss_in(&late));
    let (p99_early, p99_late) = (p99_in(&early), p99_in(&late));
    eprintln!(
        "soak {secs} s: {} plans over HTTP, {} stream commands, {} failures; RSS max {} -> {} MiB; /v1/plan p99 {:.1} -> {:.1} ms",
        lat.len(),
        answered.load(Ordering::Relaxed),
        failures.load(Ordering::Relaxed),
        rss_early / 1024,
        rss_late / 1024,
        p99_early,
        p99_late
    );
    assert_eq!(failures.load(Ordering::Relaxed), 0, "every answer as expected");
    assert!(answered.load(Ordering::Relaxed) > secs * 10, "the stream kept answering");
    // Allocator slack and a noisy machine: 10 % plus 8 MiB of memory, twice plus 10 ms of p99.
    assert!(rss_late <= rss_early + rss_early / 10 + 8 * 1024, "resident memory grew: {rss_early} -> {rss_late} KiB");
    assert!(p99_late <= 2.0 * p99_early + 10.0, "p99 latency grew: {p99_early:.1} -> {p99_late:.1} ms");
}
