//! Maps by content: the exact world and its clearance field, built once and shared, bounded in memory
//! (least recently used goes first). A ground station that sends the same map at 5 Hz pays once.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::world::{ClearanceField, World};

pub struct Map {
    pub world: World,
    pub field: ClearanceField,
}

struct Entry {
    map: Arc<Map>,
    bytes: usize,
    used: u64,
}

pub struct MapCache {
    inner: Mutex<Inner>,
    max_bytes: usize,
}

struct Inner {
    entries: HashMap<Vec<u8>, Entry>,
    bytes: usize,
    clock: u64,
    hits: u64,
    misses: u64,
}

/// What the cache holds, for /metrics.
#[derive(Clone, Copy, Debug, Default)]
pub struct CacheStats {
    pub entries: usize,
    pub bytes: usize,
    pub hits: u64,
    pub misses: u64,
}

impl MapCache {
    pub fn new(max_bytes: usize) -> Self {
        MapCache {
            inner: Mutex::new(Inner { entries: HashMap::new(), bytes: 0, clock: 0, hits: 0, misses: 0 }),
            max_bytes,
        }
    }

    /// The map for `key` (the canonical bytes of world and field settings), built by `build` on a miss
    /// (`None`: it cannot be built, and nothing is cached). The build runs outside the lock; two
    /// requests racing on one new map may both build it.
    pub fn get_or_build(&self, key: Vec<u8>, build: impl FnOnce() -> Option<Map>) -> Option<Arc<Map>> {
        {
            let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            g.clock += 1;
            let now = g.clock;
            if let Some(e) = g.entries.get_mut(&key) {
                e.used = now;
                let map = e.map.clone();
                g.hits += 1;
                return Some(map);
            }
            g.misses += 1;
        }
        let map = Arc::new(build()?);
        let bytes = map.field.bytes() + key.len() + map.world.obstacles.len() * 256;
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        if bytes > self.max_bytes {
            return Some(map);
        }
        while g.bytes + bytes > self.max_bytes {
            let Some(oldest) = g.entries.iter().min_by_key(|(_, e)| e.used).map(|(k, _)| k.clone()) else { break };
            let e = g.entries.remove(&oldest).expect("present");
            g.bytes -= e.bytes;
        }
        g.clock += 1;
        let used = g.clock;
        if let Some(old) = g.entries.insert(key, Entry { map: map.clone(), bytes, used }) {
            g.bytes -= old.bytes;
        }
        g.bytes += bytes;
        Some(map)
    }

    pub fn stats(&self) -> CacheStats {
        let g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        CacheStats { entries: g.entries.len(), bytes: g.bytes, hits: g.hits, misses: g.misses }
    }
}
