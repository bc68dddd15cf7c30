//! What a new map costs: sensed maps built from nothing (a 2000 x 2000 costmap at 0.05 m, a lidar
//! scan of 1,000 rays), a plan on a map never seen before against one on a held map (narrow
//! passage, s-passage), and a robot's cycle that brings a new occupancy grid every time.
//!
//! cargo bench --bench maps

mod common;

use common::costmap;
use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use hybrid_dwa::api::{Engine, ObstacleSpec, PlanRequest, StateSpec, WorldSpec};
use hybrid_dwa::rollout::Goal;
use hybrid_dwa::scenarios;
use hybrid_dwa::suite::small_vehicle;
use hybrid_dwa::vehicle::Vehicle;
use hybrid_dwa::world::{Bounds, Obstacle, ObstacleShape};

/// A 360-degree scan of `n` rays from the origin, returns from a ring of posts 5-15 m out.
fn scan(n: usize) -> ObstacleShape {
    let inc = std::f64::consts::TAU / n as f64;
    let ranges = (0..n).map(|k| ((k % 7) != 0).then(|| 5.0 + 10.0 * ((k as f64 * 0.618) % 1.0))).collect();
    ObstacleShape::Scan {
        origin: [0.0, 0.0],
        heading: 0.0,
        angle_min: 0.0,
        angle_increment: inc,
        ranges,
        range_min: 0.1,
        range_max: 30.0,
    }
}

fn builds(c: &mut Criterion) {
    let mut group = c.benchmark_group("map_build");
    group.sample_size(10);
    let big = costmap([0.0, 0.0], 2000, 2000, 0.05, 1.0, 1);
    group.bench_function("grid-2000x2000-0.05m/obstacle", |b| {
        b.iter(|| Obstacle::new(std::hint::black_box(big.clone())))
    });
    // The whole map as a robot's request builds it: the obstacle and the clearance field at the
    // robot's spacing (a fresh engine each time: nothing held).
    let robot = small_vehicle();
    let world = WorldSpec { obstacles: vec![ObstacleSpec::from(big)], bounds: None };
    let field = |world: &WorldSpec| {
        Engine::default().map(world, 10.0, hybrid_dwa::scaling::field_spacing(&robot)).expect("valid map")
    };
    group.bench_function("grid-2000x2000-0.05m/map", |b| b.iter(|| field(&world)));
    let world = WorldSpec { obstacles: vec![ObstacleSpec::from(scan(1000))], bounds: None };
    group.bench_function("scan-1000-rays/map", |b| b.iter(|| field(&world)));
    group.finish();
}

/// The narrow passage's drawn map with a lidar's scan (1,000 rays, 30 m) from the vehicle's start,
/// new at every cycle: the map alone (the drawn shapes' field held, the scan added), and a plan.
fn scan_on_held(c: &mut Criterion) {
    let mut group = c.benchmark_group("map_update");
    group.sample_size(20);
    let req = scenarios::by_name("narrow-passage").expect("built-in").request.plan_at_start();
    let engine = Engine::default();
    engine.plan(&req).expect("valid");
    let mut cycle = 0u64;
    let mut with_scan = || {
        cycle += 1;
        let mut req = req.clone();
        let ObstacleShape::Scan { mut ranges, heading, .. } = scan(1000) else { unreachable!() };
        // A new scan each cycle, as a lidar's: one range differs.
        ranges[0] = Some(5.0 + (cycle % 1000) as f64 * 1e-3);
        let origin = req.state.position;
        let shape = ObstacleShape::Scan {
            origin,
            heading,
            angle_min: 0.0,
            angle_increment: std::f64::consts::TAU / 1000.0,
            ranges,
            range_min: 0.1,
            range_max: 30.0,
        };
        req.world.obstacles.push(ObstacleSpec::from(shape));
        req
    };
    let spacing = hybrid_dwa::scaling::field_spacing(&req.vehicle);
    let reach = req.planner.clearance_horizon(&req.vehicle) + req.vehicle.keep_out();
    group.bench_function("scan-1000-rays/narrow-passage-map", |b| {
        b.iter_batched(&mut with_scan, |r| engine.map(&r.world, reach, spacing).expect("valid"), BatchSize::SmallInput)
    });
    group.bench_function("scan-1000-rays/narrow-passage-plan", |b| {
        b.iter_batched(&mut with_scan, |r| engine.plan(&r).expect("valid"), BatchSize::SmallInput)
    });
    group.finish();
}

/// One /v1/plan through the engine on a map it holds, and on the same map new to it.
fn new_against_held(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_map");
    group.sample_size(20);
    for name in ["narrow-passage", "s-passage"] {
        let req = scenarios::by_name(name).expect("built-in").request.plan_at_start();
        let held = Engine::default();
        held.plan(&req).expect("valid");
        group.bench_function(BenchmarkId::new("held", name), |b| b.iter(|| held.plan(std::hint::black_box(&req))));
        group.bench_function(BenchmarkId::new("new", name), |b| {
            b.iter_batched(Engine::default, |e| e.plan(&req), BatchSize::SmallInput)
        });
    }
    group.finish();
}

/// A robot (0.25 m footprint, 2 m/s) in a 4.5 m wide, 12 m long field of posts, its costmap of
/// 0.05 m cells new at every cycle.
fn robot_cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_new_grid");
    group.sample_size(20);
    let grid = costmap([0.0, -2.25], 240, 90, 0.05, 0.9, 7);
    let req = PlanRequest {
        origin: None,
        route: Vec::new(),
        vehicle: small_vehicle(),
        planner: Default::default(),
        world: WorldSpec {
            obstacles: vec![ObstacleSpec::from(grid)],
            bounds: Some(Bounds { min: [-1.0, -2.25], max: [13.0, 2.25] }),
        },
        state: StateSpec { position: [-0.5, 0.0], heading: 0.0, velocity: Default::default() },
        goal: Goal { position: [12.5, 0.0], radius: 0.5, then: None },
        evaluation: false,
        stamp: None,
        deadline: None,
    };
    let held = Engine::default();
    held.plan(&req).expect("valid");
    group.bench_function("robot-posts/held", |b| b.iter(|| held.plan(std::hint::black_box(&req))));
    group.bench_function("robot-posts/new", |b| {
        b.iter_batched(Engine::default, |e| e.plan(&req), BatchSize::SmallInput)
    });
    // The same cycle for the BARN robot's 0.508 x 0.430 m rectangle, measured exactly near contact.
    let rectangle = PlanRequest { vehicle: Vehicle { sensor: None, ..hybrid_dwa::suite::barn_robot() }, ..req.clone() };
    held.plan(&rectangle).expect("valid");
    group.bench_function("robot-posts/rectangle-held", |b| b.iter(|| held.plan(std::hint::black_box(&rectangle))));
    group.bench_function("robot-posts/rectangle-new", |b| {
        b.iter_batched(Engine::default, |e| e.plan(&rectangle), BatchSize::SmallInput)
    });
    group.finish();
}

criterion_group!(benches, builds, scan_on_held, new_against_held, robot_cycle);
criterion_main!(benches);
