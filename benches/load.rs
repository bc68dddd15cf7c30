//! HTTP load: /v1/plan on the narrow-passage map (299 obstacles, hybrid, from hover at its start)
//! and the trivial /healthz, with 1, 4 and 16 concurrent keep-alive clients against the real
//! `hdwa serve` binary on loopback. Prints throughput and p50/p99 latency per case, so the planning
//! cost and the HTTP cost can be told apart.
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
            let (lat, errors, elapsed) = rt.block_on(async {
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
                                    client
                                        .post(&url)
                                        .header("content-type", "application/json")
                                        .body(body.clone())
                                        .send()
                                        .await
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
            });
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
    let _ = server.kill();
    let _ = server.wait();
}
