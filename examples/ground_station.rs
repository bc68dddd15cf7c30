//! A ground station flying one vehicle in closed loop over zenoh (api/zenoh.md).
//!
//! It integrates the vehicle with the library's own response model at 5 Hz, publishes each state on
//! `<prefix>/vehicle/<id>/state` (world, goal, vehicle and planner ride with the first one only, or
//! again after an error naming them, e.g. when a new planner instance took the vehicle over without
//! its context), applies the newest command from `<prefix>/vehicle/<id>/command`, and prints the
//! outcome: reached, collided (footprint clearance from `World::distance`) or timeout.
//!
//! ```sh
//! hdwa serve --zenoh-listen tcp/127.0.0.1:7447 &
//! cargo run --example ground_station -- --connect tcp/127.0.0.1:7447 --scenario narrow-passage
//! ```
//! `--speedup 4` flies four times faster than real time (the planner must keep up).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Parser;
use hybrid_dwa::api::StateSpec;
use hybrid_dwa::server::zenoh::{self as hz, StateMessage};
use hybrid_dwa::vehicle::{Command, Pose, Response};
use hybrid_dwa::world::{Obstacle, World};
use serde_json::Value;

#[derive(Parser)]
struct Args {
    /// Built-in scenario to fly (`hdwa scenarios` lists them).
    #[arg(long, default_value = "aligned")]
    scenario: String,
    /// Vehicle id in the key expressions.
    #[arg(long, default_value = "uav1")]
    id: String,
    #[arg(long, default_value = "hdwa")]
    prefix: String,
    /// zenoh's own JSON5 configuration file.
    #[arg(long)]
    config: Option<PathBuf>,
    /// zenoh endpoints to connect to (the planner or a zenohd router); repeatable.
    #[arg(long)]
    connect: Vec<String>,
    /// zenoh endpoints to listen on; repeatable.
    #[arg(long)]
    listen: Vec<String>,
    /// Publishing rate in simulated time, Hz.
    #[arg(long, default_value_t = 5.0)]
    rate: f64,
    /// Wall-clock speed-up of the flight.
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
    /// Simulated-time budget, s (default: the scenario's).
    #[arg(long)]
    max_time: Option<f64>,
    /// Move the scenario's start and goal this many metres east, to fly several vehicles side by
    /// side (each is planned among the others: two on one spot would be in contact).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    east: f64,
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let args = Args::parse();
    let scenario = hybrid_dwa::scenarios::by_name(&args.scenario)
        .ok_or_else(|| format!("no built-in scenario `{}`", args.scenario))?;
    let mut req = scenario.request;
    req.start.position[1] += args.east;
    req.goal.position[1] += args.east;
    let obstacles =
        req.world.obstacles.iter().map(|o| Obstacle::new(o.shape.clone())).collect::<Result<Vec<_>, _>>()?;
    let world = World::new(obstacles, req.world.bounds);
    let dt = 1.0 / args.rate;
    let response = Response::new(&req.vehicle, dt, req.planner.envelope);
    let max_time = args.max_time.unwrap_or(req.max_time);

    let config = hz::config(args.config.as_deref(), &args.listen, &args.connect).map_err(|e| e.to_string())?;
    let session = zenoh::open(config).await?;
    let base = format!("{}/vehicle/{}", args.prefix, args.id);
    let commands = session.declare_subscriber(format!("{base}/command")).await?;
    let errors = session.declare_subscriber(format!("{base}/error")).await?;
    let publisher = session.declare_publisher(format!("{base}/state")).await?;
    // Until a planner subscribes, states would go nowhere.
    let t0 = Instant::now();
    while !publisher.matching_status().await?.matching() {
        if t0.elapsed() > Duration::from_secs(30) {
            return Err(format!("no planner subscribes to {base}/state: is `hdwa serve` up and reachable?").into());
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    eprintln!("flying {} as {base} at {} Hz (x{})", args.scenario, args.rate, args.speedup);

    let mut pose = Pose::new((&req.start).into());
    let mut command = Command::ZERO;
    let mut answered: Option<u64> = None;
    let (mut received, mut late, mut refused, mut path) = (0u64, 0u64, 0u64, 0.0);
    let mut instances = std::collections::BTreeSet::new();
    let mut send_context = true;
    let mut tick = tokio::time::interval(Duration::from_secs_f64(dt / args.speedup));
    let mut seq = 0u64;
    let outcome = loop {
        let t = seq as f64 * dt;
        let s = pose.state;
        if world.distance(s.x, s.y) - req.vehicle.radius <= 0.0 {
            break "collided";
        }
        if req.goal.distance(s.x, s.y) <= req.goal.radius {
            break "reached";
        }
        if t >= max_time {
            break "timeout";
        }
        let msg = StateMessage {
            state: StateSpec::from(&s),
            seq: Some(seq),
            stamp: None,
            context: None,
            origin: None,
            route: None,
            goal: send_context.then_some(req.goal),
            world: send_context.then(|| req.world.clone()),
            sensed: None,
            grid_update: None,
            vehicle: send_context.then(|| req.vehicle.clone()),
            planner: send_context.then(|| req.planner.clone()),
        };
        send_context = false;
        publisher.put(serde_json::to_string(&msg)?).await?;
        tick.tick().await;

        // The newest command wins; one older than the state just sent means the planner lagged.
        while let Ok(Some(sample)) = commands.try_recv() {
            let v: Value = serde_json::from_slice(&sample.payload().to_bytes())?;
            received += 1;
            let n = v["seq"].as_u64().unwrap_or(0);
            if answered.is_none_or(|a| n > a) {
                answered = Some(n);
                command = serde_json::from_value::<[f64; 3]>(v["command"].clone())?.into();
            }
            if let Some(i) = v["instance"].as_str() {
                instances.insert(i.to_string());
            }
        }
        while let Ok(Some(sample)) = errors.try_recv() {
            let v: Value = serde_json::from_slice(&sample.payload().to_bytes())?;
            refused += 1;
            eprintln!("t={t:.1} s: state {} refused: {}", v["seq"], v["error"]);
            if matches!(v["error"]["field"].as_str(), Some("world" | "goal")) {
                send_context = true;
            }
        }
        if answered != Some(seq) {
            late += 1;
        }
        let next = response.step(&pose, &command);
        path += (next.state.x - s.x).hypot(next.state.y - s.y);
        pose = next;
        seq += 1;
    };
    let s = pose.state;
    println!(
        "{outcome} at t={:.1} s, position [{:.1}, {:.1}], path {:.1} m, clearance {:.2} m; {received} commands for {seq} states, {late} steps without a fresh command, {refused} refused; planned by {instances:?}",
        seq as f64 * dt,
        s.x,
        s.y,
        path,
        world.distance(s.x, s.y) - req.vehicle.radius,
    );
    session.close().await?;
    if outcome == "reached" { Ok(()) } else { Err(format!("the flight ended: {outcome}").into()) }
}
