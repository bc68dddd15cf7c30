//! HTTP load: /v1/plan on the narrow-passage map (299 obstacles, hybrid, from hover at its start)
//! and the trivial /healthz, with 1, 4 and 16 concurrent keep-alive clients against the real
//! `hdwa serve` binary on loopback. Prints throughput and p50/p99 latency per case, so the planning
//! cost and the HTTP cost can be told apart.
//!
//! Last, /v1/plan from one client again while two long /v1/simulate flights run (the issue's "a
//! plan answers within its cycle whatever else runs"), with its p99 against the idle one's.
//!
//! cargo bench --bench load            (HDWA_LOAD_SECONDS per case, default 5)

use std::io::{BufRead, BufReader};
use std::time::{Duration, Instant};

fn percentile(sorted: &[Duration], q: f64) -> Duration {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing: run one short case then.
    let quick = !std::env::args().any(|a| a == "--bench");
    let seconds: f64 =
        std::env::var("HDWA_LOAD_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(if quick { 0.3 } else { 5.0 });
    let mut server = std::process::Command::new(env!("CARGO_BIN_EXE_hdwa"))
        .args(["serve", "--http", "127.0.0.1:0", "--no-zenoh"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start hdwa serve");
    let mut line = String::new();
    BufReader::new(server.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let base = line.trim().strip_prefix("listening on ").expect("ready line").to_string();

    let sc = hybrid_dwa::scenarios::by_name("narrow-passage").unwrap();
    let plan = serde_json::to_vec(&sc.request.plan_at_start()).unwrap();
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build().unwrap();
    println!("| route | clients | requests/s | p50 (ms) | p99 (ms) | non-200 |");
    println!("|---|---|---|---|---|---|");
    let clients: &[usize] = if quick { &[1] } else { &[1, 4, 16] };
    for route in ["/v1/plan", "/healthz"] {
        for &n in clients {
            let url = format!("{base}{route}");
            let (lat, errors, elapsed) = measure(&rt, &url, &plan, n, seconds);
            let mut lat = lat;
            lat.sort();
            if lat.is_empty() {
                println!("| {route} | {n} | 0 | - | - | {errors} |");
                continue;
            }
            println!(
                "| {route} | {n} | {:.0} | {:.2} | {:.2} | {errors} |",
                lat.len() as f64 / elapsed.as_secs_f64(),
                percentile(&lat, 0.5).as_secs_f64() * 1e3,
                percentile(&lat, 0.99).as_secs_f64() * 1e3
            );
        }
    }
    // Two flights that take minutes to compute (20 km on a fine turn-rate grid) fill the flight
    // lane; plans have their own.
    let flight = serde_json::to_vec(&serde_json::json!({
        "planner": {"turn_rate_resolution": 0.25f64.to_radians()},
        "world": {"obstacles": []},
        "start": {"position": [0, 0]},
        "goal": {"position": [20000, 0]},
        "max_time": 1200
    }))
    .unwrap();
    let url = format!("{base}/v1/plan");
    let (idle, _, _) = measure(&rt, &url, &plan, 1, seconds);
    let flights: Vec<_> = (0..2)
        .map(|_| {
            let (client, url, body) = (reqwest::Client::new(), format!("{base}/v1/simulate"), flight.clone());
            rt.spawn(async move { client.post(url).header("content-type", "application/json").body(body).send().await })
        })
        .collect();
    std::thread::sleep(Duration::from_secs(1));
    let (mut busy, errors, elapsed) = measure(&rt, &url, &plan, 1, seconds);
    let finished = flights.iter().filter(|f| f.is_finished()).count();
    let mut idle = idle;
    idle.sort();
    busy.sort();
    if let (false, false) = (idle.is_empty(), busy.is_empty()) {
        let (p99_idle, p99_busy) = (percentile(&idle, 0.99), percentile(&busy, 0.99));
        println!(
            "| /v1/plan beside 2 flights | 1 | {:.0} | {:.2} | {:.2} | {errors} |",
            busy.len() as f64 / elapsed.as_secs_f64(),
            percentile(&busy, 0.5).as_secs_f64() * 1e3,
            p99_busy.as_secs_f64() * 1e3
        );
        println!(
            "\np99 beside two flights / idle p99 (1 client, measured just before): {:.2} ({finished} of 2 flights ended early)",
            p99_busy.as_secs_f64() / p99_idle.as_secs_f64()
        );
    }
    let _ = server.kill();
    let _ = server.wait();
}

/// `n` keep-alive clients sending to `url` (GET for /healthz, else POST `body`) for `seconds`: the
/// latencies of the 200s, the count of the rest, and the wall time.
fn measure(
    rt: &tokio::runtime::Runtime,
    url: &str,
    body: &[u8],
    n: usize,
    seconds: f64,
) -> (Vec<Duration>, usize, Duration) {
    let plan = body.to_vec();
    let url = url.to_string();
    rt.block_on(async {
        let client = reqwest::Client::new();
        let deadline = Instant::now() + Duration::from_secs_f64(seconds);
        let began = Instant::now();
        let tasks: Vec<_> = (0..n)
            .map(|_| {
                let (client, url, body) = (client.clone(), url.clone(), plan.clone());
                tokio::spawn(async move {
                    let (mut lat, mut errors) = (Vec::new(), 0usize);
                    while Instant::now() < deadline {
                        let t = Instant::now();
                        let r = if url.ends_with("/healthz") {
                            client.get(&url).send().await
                        } else {
                            client.post(&url).header("content-type", "application/json").body(body.clone()).send().await
                        };
                        match r {
                            Ok(r) => {
                                let ok = r.status() == 200;
                                let _ = r.bytes().await;
                                if ok { lat.push(t.elapsed()) } else { errors += 1 }
                            }
                            Err(_) => errors += 1,
                        }
                    }
                    (lat, errors)
                })
            })
            .collect();
        let (mut all, mut errors) = (Vec::new(), 0);
        for t in tasks {
            let (l, e) = t.await.unwrap();
            all.extend(l);
            errors += e;
        }
        (all, errors, began.elapsed())
    })
}
