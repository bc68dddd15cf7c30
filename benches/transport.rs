//! One /v1/plan round trip over zenoh against one over HTTP, on loopback, same service, same request
//! (the narrow-passage scenario's start), interleaved so that both see the same machine load.
//! Prints median, p99 and mean of each, and of the planning itself (in-process `Engine::plan`),
//! so the transport overhead is the difference.
//!
//! `cargo bench --bench transport` (HDWA_BENCH_N=N round trips each, default 400).

use std::sync::Arc;
use std::time::{Duration, Instant};

use hybrid_dwa::api::Engine;
use hybrid_dwa::server::zenoh::{self as hz, Settings};
use hybrid_dwa::server::{Config, Service};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Loopback only: explicit endpoints, no multicast scouting.
fn zconfig(listen: Option<u16>, connect: Option<u16>) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    c.insert_json5("scouting/multicast/enabled", "false").unwrap();
    let eps = |p: Option<u16>| {
        serde_json::to_string(&p.map(|p| format!("tcp/127.0.0.1:{p}")).into_iter().collect::<Vec<_>>()).unwrap()
    };
    c.insert_json5("listen/endpoints", &eps(listen)).unwrap();
    c.insert_json5("connect/endpoints", &eps(connect)).unwrap();
    c
}

fn report(label: &str, mut t: Vec<Duration>) {
    t.sort();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    let p = |q: f64| t[((t.len() - 1) as f64 * q).round() as usize];
    let mean = t.iter().map(|d| us(*d)).sum::<f64>() / t.len() as f64;
    println!(
        "{label:<27} n={:<5} median {:>8.0} us   p99 {:>8.0} us   mean {:>8.0} us",
        t.len(),
        us(p(0.5)),
        us(p(0.99)),
        mean
    );
}

fn main() {
    let n: usize = std::env::var("HDWA_BENCH_N").ok().and_then(|s| s.parse().ok()).unwrap_or(400);
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    rt.block_on(async move {
        let svc = Service::new(Engine::default(), Config::default());

        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let url = format!("http://{}/v1/plan", listener.local_addr().unwrap());
        tokio::spawn(axum::serve(listener, hybrid_dwa::server::http::router(svc.clone())).into_future());

        let port = free_port();
        let settings = Settings { prefix: "bench".into(), ..Settings::default() };
        let transport = hz::start(svc.clone(), zconfig(Some(port), None), settings).await.unwrap();
        let client = zenoh::open(zconfig(None, Some(port))).await.unwrap();
        let querier = client.declare_querier("bench/plan").await.unwrap();
        let t0 = Instant::now();
        while !querier.matching_status().await.unwrap().matching() {
            assert!(t0.elapsed() < Duration::from_secs(10), "the queryable never matched");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let http = reqwest::Client::new();

        let req = hybrid_dwa::scenarios::by_name("narrow-passage").unwrap().request.plan_at_start();
        let body = serde_json::to_string(&req).unwrap();
        // The engine's reply, and the two the service adds to it (when, and after how long a wait).
        let expected = serde_json::to_string(&Engine::default().plan(&req).unwrap()).unwrap();
        let stamped = |len: usize| len > expected.len() + r#","computed_at":0,"queued":0"#.len() - 2;

        let over_zenoh = |body: String| async {
            let replies = querier.get().payload(body).await.unwrap();
            let reply = replies.recv_async().await.expect("a reply");
            match reply.result() {
                Ok(s) => s.payload().to_bytes().len(),
                Err(e) => e.payload().to_bytes().len(),
            }
        };
        let over_http = |body: String| async {
            let r = http.post(&url).header("content-type", "application/json").body(body).send().await.unwrap();
            r.bytes().await.unwrap().len()
        };

        // Warm up: the map cache, connections, allocators.
        for _ in 0..20 {
            assert!(stamped(over_zenoh(body.clone()).await), "a plan reply over zenoh");
            assert!(stamped(over_http(body.clone()).await), "a plan reply over HTTP");
        }
        // The transport alone: a request refused at parsing (no planning, no pool), an error reply.
        let (mut ze, mut he) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            let t = Instant::now();
            over_zenoh("{}".into()).await;
            ze.push(t.elapsed());
            let t = Instant::now();
            over_http("{}".into()).await;
            he.push(t.elapsed());
        }
        let (mut z, mut h, mut p) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        let engine = Arc::new(Engine::default());
        engine.plan(&req).unwrap();
        for i in 0..n {
            // Alternate which goes first, so neither always runs right after the other.
            for first in [i % 2 == 0, i % 2 != 0] {
                let t = Instant::now();
                if first {
                    over_zenoh(body.clone()).await;
                    z.push(t.elapsed());
                } else {
                    over_http(body.clone()).await;
                    h.push(t.elapsed());
                }
            }
            let t = Instant::now();
            std::hint::black_box(engine.plan(&req).unwrap());
            p.push(t.elapsed());
        }
        println!("/v1/plan round trip, narrow-passage start, {} bytes reply, loopback", expected.len());
        report("zenoh (query/reply)", z);
        report("http (reqwest, keep-alive)", h);
        report("plan only (in-process)", p);
        println!("transport alone: `{{}}` refused at parsing (error reply, no planning)");
        report("zenoh (query/reply)", ze);
        report("http (reqwest, keep-alive)", he);
        transport.close().await;
    });
}
