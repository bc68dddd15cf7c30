//! The tail of a robot's control cycle when every cycle brings a new occupancy grid: flights among
//! posts (a 0.05 m costmap of 240 x 90 cells, laid out by seeds the other benches do not use) are
//! flown once, then every state of each flight is planned again on an engine that holds no map, as
//! a companion computer sending its newest costmap each cycle would have it. Prints the median,
//! p90, p99 and largest cycle per vehicle; `--json FILE` also writes them for
//! docs/regenerate_maps.py.
//!
//! cargo bench --bench cycles

mod common;

use std::time::Instant;

use common::costmap;
use hybrid_dwa::api::{Engine, ObstacleSpec, PlanRequest, SimulateRequest, StateSpec, WorldSpec};
use hybrid_dwa::rollout::Goal;
use hybrid_dwa::suite::{barn_robot, small_vehicle};
use hybrid_dwa::vehicle::Vehicle;
use hybrid_dwa::world::Bounds;

const SEEDS: [u64; 6] = [101, 102, 103, 104, 105, 106];

/// Every cycle of the flights of `vehicle` on the maps of `seeds`, planned on a new map: seconds
/// each.
fn cycles(vehicle: &Vehicle, seeds: &[u64]) -> Vec<f64> {
    let mut out = Vec::new();
    for &seed in seeds {
        let world = WorldSpec {
            obstacles: vec![ObstacleSpec::from(costmap([0.0, -2.25], 240, 90, 0.05, 0.9, seed))],
            bounds: Some(Bounds { min: [-1.0, -2.25], max: [13.0, 2.25] }),
        };
        let flight = SimulateRequest {
            vehicle: vehicle.clone(),
            planner: Default::default(),
            origin: None,
            world,
            start: StateSpec { position: [-0.5, 0.0], heading: 0.0, velocity: Default::default() },
            goal: Goal { position: [12.5, 0.0], radius: 0.5, then: None },
            route: Vec::new(),
            max_time: 60.0,
        };
        let reply = Engine::default().simulate(&flight, None).expect("a valid flight");
        let at_start = flight.plan_at_start();
        for p in &reply.trajectory {
            let req = PlanRequest {
                state: StateSpec { position: p.position, heading: p.heading, velocity: p.velocity },
                ..at_start.clone()
            };
            let engine = Engine::default();
            let t0 = Instant::now();
            let _ = std::hint::black_box(engine.plan(&req));
            out.push(t0.elapsed().as_secs_f64());
        }
    }
    out
}

/// The value below which a fraction `q` of the sorted `xs` lie (nearest rank).
fn quantile(xs: &[f64], q: f64) -> f64 {
    xs[((q * xs.len() as f64).ceil() as usize).clamp(1, xs.len()) - 1]
}

fn main() {
    // `cargo bench` passes `--bench`; under `cargo test` (without it) one map each, to show that
    // the bench runs. A name filter is not taken.
    let args: Vec<String> = std::env::args().collect();
    let seeds = if args.iter().any(|a| a == "--bench") { &SEEDS[..] } else { &SEEDS[..1] };
    let json = args.iter().position(|a| a == "--json").and_then(|i| args.get(i + 1)).cloned();
    let vehicles = [
        ("robot-posts/disc", "a robot (0.25 m disc)", small_vehicle()),
        (
            "robot-posts/rectangle",
            "the BARN robot's 0.508 x 0.430 m rectangle",
            Vehicle { sensor: None, ..barn_robot() },
        ),
    ];
    let mut rows = Vec::new();
    println!("| cycles on a new costmap | n | median | p90 | p99 | largest |\n|---|---|---|---|---|---|");
    for (name, what, vehicle) in vehicles {
        let mut xs = cycles(&vehicle, seeds);
        xs.sort_by(f64::total_cmp);
        let ms = |q: f64| 1e3 * quantile(&xs, q);
        println!(
            "| {what} | {} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms |",
            xs.len(),
            ms(0.5),
            ms(0.9),
            ms(0.99),
            ms(1.0)
        );
        rows.push(format!(
            r#"{{"name": "{name}", "what": "{what}", "n": {}, "median": {}, "p90": {}, "p99": {}, "max": {}}}"#,
            xs.len(),
            ms(0.5),
            ms(0.9),
            ms(0.99),
            ms(1.0)
        ));
    }
    if let Some(path) = json {
        std::fs::write(&path, format!("[{}]\n", rows.join(",\n"))).expect("write the JSON");
    }
}
