//! Maps by content: the exact world and its clearance field, built once and shared, bounded in memory
//! (least recently used goes first). A ground station that sends the same map at 5 Hz pays once.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::world::{Bounds, ClearanceField, CostToGo, World};

pub struct Map {
    pub world: World,
    pub field: ClearanceField,
    /// Cost-to-go of the last few (goal, footprint) pairs flown on this map.
    navigation: Mutex<Vec<([u64; 5], Arc<CostToGo>)>>,
}

/// Goals per map whose cost-to-go is kept, and the most nodes one may have.
const GOALS_PER_MAP: usize = 4;
const NAVIGATION_NODES: usize = 250_000;

impl Map {
    pub fn new(world: World, field: ClearanceField) -> Self {
        Map { world, field, navigation: Mutex::new(Vec::new()) }
    }

    /// The navigation function toward `goal` for a footprint of `radius`, keeping `margin` metres
    /// where it can, on a grid of spacing `h`, built on first use.
    pub fn navigation(&self, goal: [f64; 2], radius: f64, margin: f64, h: f64) -> Arc<CostToGo> {
        let key = [goal[0].to_bits(), goal[1].to_bits(), radius.to_bits(), margin.to_bits(), h.to_bits()];
        if let Some((_, nav)) = self.navigation.lock().unwrap_or_else(|p| p.into_inner()).iter().find(|(k, _)| *k == key) {
            return nav.clone();
        }
        let domain = match (&self.world.bounds, self.world.extent()) {
            (Some(b), _) => *b,
            (None, Some(e)) => e.union(&Bounds { min: goal, max: goal }).expanded(50.0),
            (None, None) => Bounds { min: goal, max: goal }.expanded(50.0),
        };
        let nav = Arc::new(
            CostToGo::build(&self.field, &domain, goal, radius, margin, h, NAVIGATION_NODES).with_goal_clearance(self.world.distance(goal[0], goal[1])),
        );
        let mut list = self.navigation.lock().unwrap_or_else(|p| p.into_inner());
        if list.len() >= GOALS_PER_MAP {
            list.remove(0);
        }
        list.push((key, nav.clone()));
        nav
    }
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
        // Counted at its most: the navigation functions a map may come to hold are built later.
        let navigation = GOALS_PER_MAP * NAVIGATION_NODES * std::mem::size_of::<f32>();
        let bytes = map.field.bytes() + navigation + key.len() + map.world.obstacles.len() * 256;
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
