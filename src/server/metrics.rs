//! Prometheus text exposition, by hand: a few counters, a gauge and one histogram need no crate.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Mutex;

use super::pool::{Lane, Pool, Source};
use crate::api::CacheStats;

/// Planning-time histogram buckets, seconds.
const BUCKETS: [f64; 12] = [0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.5, 1.0, 5.0, 30.0];

#[derive(Default)]
pub struct Metrics {
    inner: Mutex<Inner>,
}

#[derive(Default)]
struct Inner {
    requests: BTreeMap<(String, u16), u64>,
    /// Per route: bucket counts, sum, count.
    work: BTreeMap<String, ([u64; BUCKETS.len()], f64, u64)>,
    /// Per lane: the same, of the time a job waited for a thread.
    waits: BTreeMap<&'static str, ([u64; BUCKETS.len()], f64, u64)>,
}

fn observe(e: &mut ([u64; BUCKETS.len()], f64, u64), seconds: f64) {
    for (i, b) in BUCKETS.iter().enumerate() {
        if seconds <= *b {
            e.0[i] += 1;
        }
    }
    e.1 += seconds;
    e.2 += 1;
}

fn histogram(
    s: &mut String,
    name: &str,
    label: &str,
    value: &str,
    (buckets, sum, count): &([u64; BUCKETS.len()], f64, u64),
) {
    for (b, n) in BUCKETS.iter().zip(buckets) {
        let _ = writeln!(s, "{name}_bucket{{{label}=\"{value}\",le=\"{b}\"}} {n}");
    }
    let _ = writeln!(s, "{name}_bucket{{{label}=\"{value}\",le=\"+Inf\"}} {count}");
    let _ = writeln!(s, "{name}_sum{{{label}=\"{value}\"}} {sum}");
    let _ = writeln!(s, "{name}_count{{{label}=\"{value}\"}} {count}");
}

impl Metrics {
    pub fn request(&self, route: &str, status: u16) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        *g.requests.entry((route.to_string(), status)).or_default() += 1;
    }

    /// Time a worker spent computing the reply of one request of `route` (a plan, simulation or
    /// fleet): only for a reply computed, not for a request refused (see `hdwa_plan_seconds`).
    pub fn work(&self, route: &str, seconds: f64) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        observe(g.work.entry(route.to_string()).or_insert(([0; BUCKETS.len()], 0.0, 0)), seconds);
    }

    /// Time one job of `lane` waited in its pool's queue for a thread.
    pub fn waited(&self, lane: Lane, seconds: f64) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        observe(g.waits.entry(lane.name()).or_insert(([0; BUCKETS.len()], 0.0, 0)), seconds);
    }

    pub fn render(&self, pools: [&Pool; 2], cache: CacheStats) -> String {
        let g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        let mut s = String::new();
        s.push_str("# HELP hdwa_requests_total Requests by route and status.\n# TYPE hdwa_requests_total counter\n");
        for ((route, status), n) in &g.requests {
            let _ = writeln!(s, "hdwa_requests_total{{route=\"{route}\",status=\"{status}\"}} {n}");
        }
        s.push_str(concat!(
            "# HELP hdwa_plan_seconds Time a worker spent computing a reply, by route: one count per plan, simulation or fleet ",
            "computed; requests refused (bad input, over a cap, overloaded, stale or past the deadline) are not counted.\n",
            "# TYPE hdwa_plan_seconds histogram\n"
        ));
        for (route, h) in &g.work {
            histogram(&mut s, "hdwa_plan_seconds", "route", route, h);
        }
        s.push_str("# HELP hdwa_queue_wait_seconds Time a job waited for a thread, by lane (plan: single cycles; flight: simulations and fleets).\n# TYPE hdwa_queue_wait_seconds histogram\n");
        for (lane, h) in &g.waits {
            histogram(&mut s, "hdwa_queue_wait_seconds", "lane", lane, h);
        }
        s.push_str("# HELP hdwa_in_flight Planning jobs running or queued, both lanes.\n# TYPE hdwa_in_flight gauge\n");
        s.push_str("# HELP hdwa_rejected_total Planning jobs refused because a pool was full, both lanes.\n# TYPE hdwa_rejected_total counter\n");
        for (name, src) in [("http", Source::Http), ("zenoh", Source::Zenoh)] {
            let _ = writeln!(
                s,
                "hdwa_in_flight{{source=\"{name}\"}} {}",
                pools.iter().map(|p| p.in_flight(src)).sum::<usize>()
            );
            let _ = writeln!(
                s,
                "hdwa_rejected_total{{source=\"{name}\"}} {}",
                pools.iter().map(|p| p.rejected(src)).sum::<usize>()
            );
        }
        s.push_str("# HELP hdwa_lane_in_flight Jobs running or queued by lane.\n# TYPE hdwa_lane_in_flight gauge\n");
        for p in pools {
            let _ = writeln!(
                s,
                "hdwa_lane_in_flight{{lane=\"{}\"}} {}",
                p.lane.name(),
                p.in_flight(Source::Http) + p.in_flight(Source::Zenoh)
            );
        }
        let _ = writeln!(
            s,
            "# TYPE hdwa_pool_workers gauge\nhdwa_pool_workers {}",
            pools.iter().map(|p| p.workers).sum::<usize>()
        );
        let _ = writeln!(s, "# TYPE hdwa_map_cache_entries gauge\nhdwa_map_cache_entries {}", cache.entries);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_bytes gauge\nhdwa_map_cache_bytes {}", cache.bytes);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_hits_total counter\nhdwa_map_cache_hits_total {}", cache.hits);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_misses_total counter\nhdwa_map_cache_misses_total {}", cache.misses);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_joined_total counter\nhdwa_map_cache_joined_total {}", cache.joined);
        s
    }
}
