//! Which live instance plans which vehicle: rendezvous (highest-random-weight) hashing of the vehicle
//! id over the instance ids seen as liveliness tokens. Every instance computes the same owner from
//! the same membership without talking to the others, and when an instance leaves only its own
//! vehicles move (each to whichever remaining instance scores highest for it).

use std::collections::BTreeSet;
use std::sync::RwLock;

/// The set of live instances, always including this one.
pub struct Membership {
    me: String,
    live: RwLock<BTreeSet<String>>,
}

impl Membership {
    pub fn new(me: &str) -> Self {
        Membership { me: me.to_string(), live: RwLock::new(BTreeSet::from([me.to_string()])) }
    }

    pub fn me(&self) -> &str {
        &self.me
    }

    pub fn join(&self, id: &str) {
        self.live.write().unwrap_or_else(|p| p.into_inner()).insert(id.to_string());
    }

    /// An instance's token went away. Our own token only disappears when our session closes, and we
    /// keep counting ourselves so that a lone instance still plans everything.
    pub fn leave(&self, id: &str) {
        if id != self.me {
            self.live.write().unwrap_or_else(|p| p.into_inner()).remove(id);
        }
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
    instances.into_iter().map(|i| (weight(i, vehicle), i)).max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(a.1))).map(|(_, i)| i)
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
