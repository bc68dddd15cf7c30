//! Which live instance plans which vehicle: rendezvous (highest-random-weight) hashing of the vehicle
//! id over the instance ids seen as liveliness tokens. Every instance computes the same owner from
//! the same membership without talking to the others, and when an instance leaves only its own
//! vehicles move (each to whichever remaining instance scores highest for it).

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, RwLock};
use std::time::{Duration, Instant};

/// The set of live instances, always including this one, and when it last changed.
pub struct Membership {
    me: String,
    live: RwLock<BTreeSet<String>>,
    /// When the set last changed (never, for a lone instance that has seen no other).
    changed: Mutex<Option<Instant>>,
    /// Counts the changes.
    epoch: AtomicU64,
}

impl Membership {
    pub fn new(me: &str) -> Self {
        Membership {
            me: me.to_string(),
            live: RwLock::new(BTreeSet::from([me.to_string()])),
            changed: Mutex::new(None),
            epoch: AtomicU64::new(0),
        }
    }

    pub fn me(&self) -> &str {
        &self.me
    }

    pub fn join(&self, id: &str) {
        if self.live.write().unwrap_or_else(|p| p.into_inner()).insert(id.to_string()) {
            self.touch();
        }
    }

    /// An instance's token went away. Our own token only disappears when our session closes, and we
    /// keep counting ourselves so that a lone instance still plans everything.
    pub fn leave(&self, id: &str) {
        if id != self.me && self.live.write().unwrap_or_else(|p| p.into_inner()).remove(id) {
            self.touch();
        }
    }

    fn touch(&self) {
        self.epoch.fetch_add(1, Ordering::Relaxed);
        *self.changed.lock().unwrap_or_else(|p| p.into_inner()) = Some(Instant::now());
    }

    /// Changes so far: a plan begun under one epoch and finished under another may answer a
    /// state that another instance owned, and answered, in between.
    pub fn epoch(&self) -> u64 {
        self.epoch.load(Ordering::Relaxed)
    }

    /// How long until the membership has been still for `settle` (`None`: it has). Right after a
    /// change two instances may both think they own a vehicle (their views meet about one round
    /// trip later); an instance holds its commands until its view has had that long to settle.
    pub fn unsettled_for(&self, settle: Duration) -> Option<Duration> {
        let changed = (*self.changed.lock().unwrap_or_else(|p| p.into_inner()))?;
        settle.checked_sub(changed.elapsed()).filter(|d| !d.is_zero())
    }

    pub fn live(&self) -> Vec<String> {
        self.live.read().unwrap_or_else(|p| p.into_inner()).iter().cloned().collect()
    }

    /// The instance that plans `vehicle` under the current membership.
    pub fn owner(&self, vehicle: &str) -> String {
        let live = self.live.read().unwrap_or_else(|p| p.into_inner());
        owner(live.iter().map(String::as_str), vehicle).unwrap_or(&self.me).to_string()
    }

    pub fn owns(&self, vehicle: &str) -> bool {
        let live = self.live.read().unwrap_or_else(|p| p.into_inner());
        owner(live.iter().map(String::as_str), vehicle) == Some(self.me.as_str())
    }
}

/// Highest-random-weight choice; ties (astronomically unlikely) go to the smaller id so that every
/// instance agrees.
pub fn owner<'a>(instances: impl IntoIterator<Item = &'a str>, vehicle: &str) -> Option<&'a str> {
    instances
        .into_iter()
        .map(|i| (weight(i, vehicle), i))
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(a.1)))
        .map(|(_, i)| i)
}

/// A hash that is the same in every build and on every machine (std's hashers promise neither):
/// FNV-1a over both ids with a separator, then the splitmix64 finaliser to spread the bits.
pub fn weight(instance: &str, vehicle: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in instance.bytes().chain([0xff]).chain(vehicle.bytes()) {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h ^= h >> 30;
    h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^ (h >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_leavers_vehicles_move() {
        let all = ["a", "b", "c"];
        let vehicles: Vec<String> = (0..300).map(|i| format!("uav{i}")).collect();
        let mut moved = 0;
        let mut counts = [0; 3];
        for v in &vehicles {
            let before = owner(all, v).unwrap();
            counts[all.iter().position(|i| *i == before).unwrap()] += 1;
            let after = owner(["a", "c"], v).unwrap();
            if before != "b" {
                assert_eq!(before, after, "{v} moved although its owner stayed");
            } else {
                moved += 1;
            }
        }
        assert_eq!(moved, counts[1]);
        // Roughly a third each.
        assert!(counts.iter().all(|&n| (60..=140).contains(&n)), "{counts:?}");
    }

    #[test]
    fn a_lone_instance_owns_everything() {
        let m = Membership::new("me");
        assert!(m.owns("anything"));
        m.leave("me");
        assert!(m.owns("anything"));
    }
}
