//! Prometheus text exposition, by hand: a few counters, a gauge and one histogram need no crate.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Mutex;

use super::pool::{Pool, Source};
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
}

impl Metrics {
    pub fn request(&self, route: &str, status: u16) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        *g.requests.entry((route.to_string(), status)).or_default() += 1;
    }

    /// Time spent planning (on a worker) for one request of `route`.
    pub fn work(&self, route: &str, seconds: f64) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        let e = g.work.entry(route.to_string()).or_insert(([0; BUCKETS.len()], 0.0, 0));
        for (i, b) in BUCKETS.iter().enumerate() {
            if seconds <= *b {
                e.0[i] += 1;
            }
        }
        e.1 += seconds;
        e.2 += 1;
    }

    pub fn render(&self, pool: &Pool, cache: CacheStats) -> String {
        let g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        let mut s = String::new();
        s.push_str("# HELP hdwa_requests_total Requests by route and status.\n# TYPE hdwa_requests_total counter\n");
        for ((route, status), n) in &g.requests {
            let _ = writeln!(s, "hdwa_requests_total{{route=\"{route}\",status=\"{status}\"}} {n}");
        }
        s.push_str("# HELP hdwa_plan_seconds Time spent planning or simulating per request.\n# TYPE hdwa_plan_seconds histogram\n");
        for (route, (buckets, sum, count)) in &g.work {
            for (b, n) in BUCKETS.iter().zip(buckets) {
                let _ = writeln!(s, "hdwa_plan_seconds_bucket{{route=\"{route}\",le=\"{b}\"}} {n}");
            }
            let _ = writeln!(s, "hdwa_plan_seconds_bucket{{route=\"{route}\",le=\"+Inf\"}} {count}");
            let _ = writeln!(s, "hdwa_plan_seconds_sum{{route=\"{route}\"}} {sum}");
            let _ = writeln!(s, "hdwa_plan_seconds_count{{route=\"{route}\"}} {count}");
        }
        s.push_str("# HELP hdwa_in_flight Planning jobs running or queued.\n# TYPE hdwa_in_flight gauge\n");
        s.push_str("# HELP hdwa_rejected_total Planning jobs refused because the pool was full.\n# TYPE hdwa_rejected_total counter\n");
        for (name, src) in [("http", Source::Http), ("zenoh", Source::Zenoh)] {
            let _ = writeln!(s, "hdwa_in_flight{{source=\"{name}\"}} {}", pool.in_flight(src));
            let _ = writeln!(s, "hdwa_rejected_total{{source=\"{name}\"}} {}", pool.rejected(src));
        }
        let _ = writeln!(s, "# TYPE hdwa_pool_workers gauge\nhdwa_pool_workers {}", pool.workers);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_entries gauge\nhdwa_map_cache_entries {}", cache.entries);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_bytes gauge\nhdwa_map_cache_bytes {}", cache.bytes);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_hits_total counter\nhdwa_map_cache_hits_total {}", cache.hits);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_misses_total counter\nhdwa_map_cache_misses_total {}", cache.misses);
        let _ = writeln!(s, "# TYPE hdwa_map_cache_joined_total counter\nhdwa_map_cache_joined_total {}", cache.joined);
        s
    }
}
