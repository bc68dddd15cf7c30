//! Maps by content: the exact world and its clearance field, built once and shared, bounded in memory
//! (least recently used goes first). A ground station that sends the same map at 5 Hz pays once, and
//! so do ten that send a new map at the same moment: the first request builds it, the others wait
//! for that build (single flight) instead of each building their own.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, OnceLock};

use super::{ApiError, ObstacleSpec};
use crate::world::{Bounds, ClearanceField, CostToGo, ObstacleShape, World};

/// The canonical bytes of the still obstacles among `obstacles` and of `bounds`, for a cache key:
/// each obstacle as its JSON, but an occupancy grid's cells as their bytes (a 2000 x 2000 costmap
/// is then 4 MB copied, not 5.3 MB of base64 written and scanned), each part length-prefixed so
/// that no two worlds give the same bytes.
pub fn world_key<'a>(obstacles: impl Iterator<Item = &'a ObstacleSpec>, bounds: Option<&Bounds>) -> Vec<u8> {
    let mut key = Vec::new();
    let part = |key: &mut Vec<u8>, tag: u8, bytes: &[u8]| {
        key.push(tag);
        key.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        key.extend_from_slice(bytes);
    };
    for o in obstacles.filter(|o| o.velocity.is_none()) {
        match &o.shape {
            ObstacleShape::OccupancyGrid { origin, resolution, width, height, data, occupied_threshold, unknown } => {
                let head = serde_json::to_vec(&(origin, resolution, width, height, occupied_threshold, unknown));
                part(&mut key, b'G', &head.expect("a grid's fields serialise"));
                // i8 and u8 share a layout.
                part(&mut key, b'D', &data.0.iter().map(|&v| v as u8).collect::<Vec<u8>>());
            }
            shape => part(&mut key, b'O', &serde_json::to_vec(shape).expect("a shape serialises")),
        }
    }
    part(&mut key, b'B', &serde_json::to_vec(&bounds).expect("bounds serialise"));
    key
}

/// A map's key: its bytes (compared whole) and their hash, computed once, so that a large key is
/// hashed once per request however often the cache looks it up.
#[derive(Clone, PartialEq, Eq)]
struct Key {
    hash: u64,
    bytes: Arc<[u8]>,
}

impl Key {
    fn new(bytes: Vec<u8>) -> Self {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        bytes.hash(&mut h);
        Key { hash: h.finish(), bytes: bytes.into() }
    }
}

impl Hash for Key {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.hash);
    }
}

pub struct Map {
    pub world: Arc<World>,
    pub field: ClearanceField,
    /// Cost-to-go of the last few (goal, footprint) pairs flown on this map.
    navigation: Mutex<Vec<([u64; 5], Arc<CostToGo>)>>,
}

/// Goals per map whose cost-to-go is kept, and the most nodes one may have.
const GOALS_PER_MAP: usize = 4;
const NAVIGATION_NODES: usize = 250_000;

impl Map {
    /// The field keeps the world beside it, for a vehicle outline's exact clearance near contact.
    pub fn new(world: World, field: ClearanceField) -> Self {
        let world = Arc::new(world);
        Map { field: field.with_world(world.clone()), world, navigation: Mutex::new(Vec::new()) }
    }

    /// The navigation function toward `goal` for a footprint of `radius`, keeping `margin` metres
    /// where it can, on a grid of spacing `h`, built on first use.
    pub fn navigation(&self, goal: [f64; 2], radius: f64, margin: f64, h: f64) -> Arc<CostToGo> {
        let key = [goal[0].to_bits(), goal[1].to_bits(), radius.to_bits(), margin.to_bits(), h.to_bits()];
        if let Some((_, nav)) =
            self.navigation.lock().unwrap_or_else(|p| p.into_inner()).iter().find(|(k, _)| *k == key)
        {
            return nav.clone();
        }
        let domain = match (&self.world.bounds, self.world.extent()) {
            (Some(b), _) => *b,
            (None, Some(e)) => e.union(&Bounds { min: goal, max: goal }).expanded(50.0),
            (None, None) => Bounds { min: goal, max: goal }.expanded(50.0),
        };
        let nav = Arc::new(
            CostToGo::build(&self.field, &domain, goal, radius, margin, h, NAVIGATION_NODES)
                .with_goal_clearance(self.world.distance(goal[0], goal[1])),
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

/// The outcome of one build, shared by every request that asked for the map while it ran.
type Building = Arc<OnceLock<Result<Arc<Map>, ApiError>>>;

struct Inner {
    entries: HashMap<Key, Entry>,
    /// Maps being built now, by key.
    building: HashMap<Key, Building>,
    bytes: usize,
    clock: u64,
    hits: u64,
    misses: u64,
    joined: u64,
}

/// What the cache holds, for /metrics.
#[derive(Clone, Copy, Debug, Default)]
pub struct CacheStats {
    pub entries: usize,
    pub bytes: usize,
    pub hits: u64,
    pub misses: u64,
    /// Misses that waited for another request's build of the same map rather than building it.
    pub joined: u64,
}

impl MapCache {
    pub fn new(max_bytes: usize) -> Self {
        MapCache {
            inner: Mutex::new(Inner {
                entries: HashMap::new(),
                building: HashMap::new(),
                bytes: 0,
                clock: 0,
                hits: 0,
                misses: 0,
                joined: 0,
            }),
            max_bytes,
        }
    }

    /// The map for `key` (the canonical bytes of world and field settings), built by `build` on a miss
    /// (an error: it cannot be built, and nothing is cached). The build runs outside the cache's lock;
    /// a request that misses while another builds the same key waits for that build and shares its
    /// result, error included.
    pub fn get_or_build(
        &self,
        key: Vec<u8>,
        build: impl FnOnce() -> Result<Map, ApiError>,
    ) -> Result<Arc<Map>, ApiError> {
        let key = Key::new(key);
        let (flight, mine) = {
            let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            g.clock += 1;
            let now = g.clock;
            if let Some(e) = g.entries.get_mut(&key) {
                e.used = now;
                let map = e.map.clone();
                g.hits += 1;
                return Ok(map);
            }
            g.misses += 1;
            match g.building.get(&key) {
                Some(flight) => {
                    let flight = flight.clone();
                    g.joined += 1;
                    (flight, false)
                }
                None => {
                    let flight = Building::default();
                    g.building.insert(key.clone(), flight.clone());
                    (flight, true)
                }
            }
        };
        if !mine {
            // Blocks until the builder's `get_or_init` below returns; runs `build` only if that one
            // panicked before setting a value.
            return flight.get_or_init(|| build().map(Arc::new)).clone();
        }
        let result = flight.get_or_init(|| build().map(Arc::new)).clone();
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        g.building.remove(&key);
        let Ok(map) = &result else { return result };
        // Counted at its most: the navigation functions a map may come to hold are built later,
        // each with three values per node (cost, way back, room).
        let navigation = GOALS_PER_MAP * NAVIGATION_NODES * 3 * std::mem::size_of::<f32>();
        let bytes = map.field.bytes() + navigation + key.bytes.len() + map.world.obstacles.len() * 256;
        if bytes > self.max_bytes {
            return result;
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
        result
    }

    pub fn stats(&self) -> CacheStats {
        let g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        CacheStats { entries: g.entries.len(), bytes: g.bytes, hits: g.hits, misses: g.misses, joined: g.joined }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Barrier;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn tiny_map() -> Map {
        let world = World::new(Vec::new(), Some(Bounds { min: [0.0, 0.0], max: [10.0, 10.0] }));
        let field = ClearanceField::build(&world, 10.0, 1.0, 10_000);
        Map::new(world, field)
    }

    #[test]
    fn requests_racing_on_one_new_map_build_it_once_and_share_it() {
        let cache = MapCache::new(1 << 30);
        let builds = AtomicUsize::new(0);
        let start = Barrier::new(4);
        let maps: Vec<Arc<Map>> = std::thread::scope(|s| {
            let racers: Vec<_> = (0..4)
                .map(|_| {
                    s.spawn(|| {
                        start.wait();
                        cache.get_or_build(b"one map".to_vec(), || {
                            builds.fetch_add(1, Ordering::SeqCst);
                            // Long enough that every racer misses while the first one builds.
                            std::thread::sleep(std::time::Duration::from_millis(300));
                            Ok(tiny_map())
                        })
                    })
                })
                .collect();
            racers.into_iter().map(|r| r.join().unwrap().unwrap()).collect()
        });
        assert_eq!(builds.load(Ordering::SeqCst), 1, "the map was built once");
        assert!(maps.iter().all(|m| Arc::ptr_eq(m, &maps[0])), "and every request got that one");
        let stats = cache.stats();
        assert_eq!((stats.entries, stats.misses, stats.joined), (1, 4, 3));
    }

    #[test]
    fn a_failed_build_is_shared_with_the_waiters_and_not_cached() {
        let cache = MapCache::new(1 << 30);
        let start = Barrier::new(2);
        let results: Vec<_> = std::thread::scope(|s| {
            let racers: Vec<_> = (0..2)
                .map(|_| {
                    s.spawn(|| {
                        start.wait();
                        cache.get_or_build(b"bad map".to_vec(), || {
                            std::thread::sleep(std::time::Duration::from_millis(300));
                            Err(ApiError::too_large("world.obstacles", "too intricate"))
                        })
                    })
                })
                .collect();
            racers.into_iter().map(|r| r.join().unwrap()).collect()
        });
        for r in &results {
            assert_eq!(r.as_ref().err().map(|e| e.field.clone()), Some(Some("world.obstacles".to_string())));
        }
        assert_eq!(cache.stats().entries, 0);
        // The next request tries again.
        assert!(cache.get_or_build(b"bad map".to_vec(), || Ok(tiny_map())).is_ok());
    }
}
