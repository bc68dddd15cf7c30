//! Planning speed: one cycle per mode at the paper's resolution on the narrow-passage map (299
//! obstacles), from hover at the start, from the hybrid flight's state after 8 s (cruise, in the
//! passage) and from the non-holonomic flight's at its top speed (fast, above the transition speed),
//! the hybrid cycles searched exhaustively, the hybrid cruise cycle among ten moving obstacles, and
//! each whole scenario.
//! Throughput is candidate rollout steps (candidates x horizon/dt) per second.
//!
//! cargo bench --bench planner

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use hybrid_dwa::api::{Engine, planner_for};
use hybrid_dwa::scenarios;
use hybrid_dwa::sim::{self, Budget};
use hybrid_dwa::vehicle::State;
use hybrid_dwa::window::Mode;

fn cycles(c: &mut Criterion) {
    let engine = Engine::default();
    let sc = scenarios::by_name("narrow-passage").expect("built-in");
    let req = &sc.request;
    let map = engine
        .map(
            &req.world,
            req.planner.clearance_horizon(&req.vehicle) + req.vehicle.radius,
            hybrid_dwa::scaling::field_spacing(&req.vehicle),
        )
        .expect("valid map");
    let start = State::from(&req.start);
    // A cruise state: where the hybrid flight is after 8 s.
    let mut hybrid = planner_for(&req.vehicle, &req.planner, &map, &req.goal);
    let flight = sim::simulate(
        &mut hybrid,
        &map.world,
        &map.field,
        &Default::default(),
        &start,
        std::slice::from_ref(&req.goal),
        Budget::new(8.0),
        None,
        sim::wall_clock,
    );
    let cruise = flight.steps.last().expect("steps").state;
    // A fast state, above the transition speed: the non-holonomic flight at its top speed.
    let mut params = req.planner.clone();
    params.mode = Mode::Nonholonomic;
    let mut fast_planner = planner_for(&req.vehicle, &params, &map, &req.goal);
    let flight = sim::simulate(
        &mut fast_planner,
        &map.world,
        &map.field,
        &Default::default(),
        &start,
        std::slice::from_ref(&req.goal),
        Budget::new(60.0),
        None,
        sim::wall_clock,
    );
    let fast =
        flight.steps.iter().max_by(|a, b| a.state.velocity.vx.total_cmp(&b.state.velocity.vx)).expect("steps").state;
    assert!(fast.velocity.vx > req.vehicle.transition_speed, "the fast state is fast");

    let mut group = c.benchmark_group("plan_cycle");
    for (label, state) in [("hover", start), ("cruise", cruise), ("fast", fast)] {
        for mode in Mode::ALL {
            let mut params = req.planner.clone();
            params.mode = mode;
            let mut planner = planner_for(&req.vehicle, &params, &map, &req.goal);
            let n = planner.plan(&state, &req.goal, &map.field, false).evaluated;
            group.throughput(Throughput::Elements((n * params.rollout_steps()) as u64));
            group.bench_function(BenchmarkId::new(label, mode.name()), |b| {
                b.iter(|| planner.plan(std::hint::black_box(&state), &req.goal, &map.field, false))
            });
        }
    }
    // The hybrid cycles searched exhaustively (`planner.search`), as before the coarse-to-fine
    // search: every candidate of the paper's grid rolled out.
    for (label, state) in [("hover-exhaustive", start), ("cruise-exhaustive", cruise)] {
        let params = hybrid_dwa::planner::PlannerParams {
            search: hybrid_dwa::search::Search::Exhaustive,
            ..req.planner.clone()
        };
        let mut planner = planner_for(&req.vehicle, &params, &map, &req.goal);
        group.bench_function(BenchmarkId::new(label, "hybrid"), |b| {
            b.iter(|| planner.plan(std::hint::black_box(&state), &req.goal, &map.field, false))
        });
    }
    // The hybrid cruise cycle again, among ten moving obstacles (2 m circles 30-75 m around the
    // vehicle, 10 m/s, headings spread round the compass): the cost of time-indexed clearance.
    let movers = (0..10)
        .map(|i| {
            let (bearing, range, course) = (i as f64 * 0.628, 30.0 + 5.0 * i as f64, i as f64 * 2.4);
            let center = [cruise.x + range * bearing.cos(), cruise.y + range * bearing.sin()];
            let obstacle =
                hybrid_dwa::world::Obstacle::new(hybrid_dwa::world::ObstacleShape::Circle { center, radius: 2.0 })
                    .expect("a circle");
            hybrid_dwa::world::Mover { obstacle, velocity: [10.0 * course.cos(), 10.0 * course.sin()] }
        })
        .collect();
    let traffic = hybrid_dwa::world::Traffic::new(movers);
    let mut planner = planner_for(&req.vehicle, &req.planner, &map, &req.goal);
    group.bench_function(BenchmarkId::new("cruise-10-moving", "hybrid"), |b| {
        b.iter(|| planner.plan_among(std::hint::black_box(&cruise), &req.goal, &map.field, &traffic, 0.0, false))
    });
    // The hybrid cycles with the state-space response model (vehicle.model): no fan tables, each
    // candidate steps the whole coupled model; from the same states, at trim.
    let coupled =
        hybrid_dwa::vehicle::Vehicle { model: hybrid_dwa::vehicle::ResponseModel::StateSpace, ..req.vehicle.clone() };
    for (label, state) in [("hover-state-space", start), ("cruise-state-space", cruise)] {
        let mut planner = planner_for(&coupled, &req.planner, &map, &req.goal);
        group.bench_function(BenchmarkId::new(label, "hybrid"), |b| {
            b.iter(|| planner.plan(std::hint::black_box(&state), &req.goal, &map.field, false))
        });
    }
    group.finish();
}

fn flights(c: &mut Criterion) {
    let engine = Engine::default();
    let mut group = c.benchmark_group("simulate");
    group.sample_size(10);
    for sc in scenarios::builtin() {
        for mode in Mode::ALL {
            let mut req = sc.request.clone();
            req.planner.mode = mode;
            engine.simulate(&req, None).expect("valid scenario");
            group.bench_function(BenchmarkId::new(&sc.name, mode.name()), |b| b.iter(|| engine.simulate(&req, None)));
        }
    }
    group.finish();
}

/// The whole /v1/plan path minus HTTP: validation, the cached map, a fresh planner, the reply.
fn engine(c: &mut Criterion) {
    let engine = Engine::default();
    let req = scenarios::by_name("narrow-passage").expect("built-in").request.plan_at_start();
    engine.plan(&req).expect("valid");
    c.bench_function("engine_plan/narrow-passage/hybrid", |b| b.iter(|| engine.plan(std::hint::black_box(&req))));
}

criterion_group!(benches, cycles, engine, flights);
criterion_main!(benches);
