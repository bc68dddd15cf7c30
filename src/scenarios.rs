//! The built-in scenarios: the paper-like maps of `web/scenarios/` and three encounters with a moving
//! obstacle (crossing, head-on, overtaking), embedded in the binary.

use crate::api::{Scenario, parse};

const FILES: [&str; 7] = [
    include_str!("../web/scenarios/aligned.json"),
    include_str!("../web/scenarios/narrow-passage.json"),
    include_str!("../web/scenarios/wall-before-target.json"),
    include_str!("../web/scenarios/s-passage.json"),
    include_str!("../web/scenarios/crossing-aircraft.json"),
    include_str!("../web/scenarios/head-on.json"),
    include_str!("../web/scenarios/overtaking.json"),
];

/// Every built-in scenario, in a fixed order.
pub fn builtin() -> Vec<Scenario> {
    FILES.iter().map(|f| parse(f.as_bytes()).expect("built-in scenarios are valid")).collect()
}

pub fn by_name(name: &str) -> Option<Scenario> {
    builtin().into_iter().find(|s| s.name == name)
}
