//! A fleet over the zenoh stream, as ground stations would fly one: each vehicle publishes its
//! state, takes the command its owner instance answers and flies it for one period (with the
//! service's own response model, standing in for the aircraft), while the test referees every pair
//! exactly along the flown segments. The instances deconflict through the intents they announce on
//! `<prefix>/vehicle/<id>/intent`; nothing in the states tells one vehicle about another.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use crate::common::zenoh::*;
use hybrid_dwa::api::Engine;
use hybrid_dwa::api::{StateSpec, WorldSpec};
use hybrid_dwa::geo::{Origin, Tangent};
use hybrid_dwa::planner::PlannerParams;
use hybrid_dwa::rollout::Goal;
use hybrid_dwa::server::zenoh::{self as hz, Settings, StateMessage, Transport, shard};
use hybrid_dwa::server::{Config, Service};
use hybrid_dwa::vehicle::{Pose, Response, State, Vehicle, Velocity};
use hybrid_dwa::window::Mode;
use hybrid_dwa::world::closest_between;
use serde_json::Value;
use zenoh::Session;

/// One flight at a time: each test runs two instances and a ground station in lock step, and two
/// swaps flown at once on 2 cores measure the machine as much as the deconfliction.
static ONE_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

struct Aircraft {
    id: String,
    state: State,
    goal: Goal,
    vehicle: Vehicle,
    planner: PlannerParams,
    /// Its ground station publishes states (a quiet one sent its first and then nothing).
    streams: bool,
    arrived: Option<usize>,
    /// Its station's local frame, when it is not the test's: the origin it sends, about which its
    /// states and goal are given (the test flies every aircraft in the frame at [`COMMON`]).
    frame: Option<Origin>,
}

/// The frame the test flies and referees in, when aircraft report in frames of their own.
const COMMON: Origin = Origin { lat: 47.397742, lon: 8.545594, alt: 0.0 };

/// A point and a heading of the frame at [`COMMON`] in the frame at `to`: through latitude and
/// longitude, the heading by a point 100 m ahead.
fn reframed(to: Origin, p: [f64; 2], heading: f64) -> ([f64; 2], f64) {
    let (from, to) = (Tangent::new(COMMON), Tangent::new(to));
    let at = |q: [f64; 2]| {
        let (lat, lon) = from.lat_lon(q);
        to.local(lat, lon)
    };
    let (q, ahead) = (at(p), at([p[0] + 100.0 * heading.cos(), p[1] + 100.0 * heading.sin()]));
    (q, (ahead[1] - q[1]).atan2(ahead[0] - q[0]))
}

impl Aircraft {
    fn new(id: String, position: [f64; 2], heading: f64, goal: [f64; 2]) -> Self {
        let planner = PlannerParams { mode: Mode::Hybrid, ..PlannerParams::default() };
        let state = State { x: position[0], y: position[1], heading, velocity: Velocity::ZERO };
        Aircraft {
            id,
            state,
            goal: Goal { position: goal, radius: 5.0, then: None },
            vehicle: Vehicle::default(),
            planner,
            streams: true,
            arrived: None,
            frame: None,
        }
    }

    fn message(&self, seq: u64, stamp: f64, world: &WorldSpec) -> String {
        let first = seq == 0;
        let (mut state, mut goal) = (self.state, self.goal);
        if let Some(o) = self.frame {
            ([state.x, state.y], state.heading) = reframed(o, [state.x, state.y], state.heading);
            goal.position = reframed(o, goal.position, 0.0).0;
        }
        let m = StateMessage {
            state: StateSpec::from(&state),
            seq: Some(seq),
            stamp: Some(stamp),
            context: None,
            origin: if first { self.frame } else { None },
            route: None,
            goal: first.then_some(goal),
            world: first.then(|| world.clone()),
            sensed: None,
            grid_update: None,
            vehicle: first.then(|| self.vehicle.clone()),
            planner: first.then(|| self.planner.clone()),
        };
        serde_json::to_string(&m).unwrap()
    }
}

/// Two peer instances `a` and `b` under `prefix` whose clocks take the test's simulated stamps
/// (a stamp is when a state holds; the test flies faster or slower than the wall clock).
async fn two_instances(prefix: &str) -> (Transport, Transport, Session) {
    let (pa, pb) = (free_port(), free_port());
    let settings = |id: &str| Settings {
        prefix: prefix.into(),
        instance: Some(id.into()),
        max_age: Duration::from_secs(3600),
        ..Settings::default()
    };
    let (_, a) = instance_with(settings("a"), pa, &[]).await;
    let (_, b) = instance_with(settings("b"), pb, &[pa]).await;
    until("the instances to see each other", || a.live_instances().len() == 2 && b.live_instances().len() == 2).await;
    // Peers do not relay for each other: the ground station talks to both.
    let c = client(&[pa, pb]).await;
    // Both instances subscribe to the states before the first is sent.
    for id in ["a", "b"] {
        querier(&c, &format!("{prefix}/instance/{id}/plan")).await;
    }
    (a, b, c)
}

/// Two instances `a` and `b` under `prefix`, clients of the router on `port` (zenohd), as is the
/// ground station: nothing goes from one to another but through the router.
async fn two_routed_instances(prefix: &str, port: u16) -> (Transport, Transport, Session) {
    let settings = |id: &str| Settings {
        prefix: prefix.into(),
        instance: Some(id.into()),
        max_age: Duration::from_secs(3600),
        ..Settings::default()
    };
    let start = |id: &str| {
        let svc = Service::new(Engine::default(), Config::default());
        hz::start(svc, client_config(port), settings(id))
    };
    let (a, b) = (start("a").await.expect("a starts"), start("b").await.expect("b starts"));
    until("the instances to see each other", || a.live_instances().len() == 2 && b.live_instances().len() == 2).await;
    let c = zenoh::open(client_config(port)).await.unwrap();
    for id in ["a", "b"] {
        querier(&c, &format!("{prefix}/instance/{id}/plan")).await;
    }
    (a, b, c)
}

/// `n` hybrid aircraft on a circle of `radius` m, each bound for the opposite point, taking turns
/// between the instances (`ids`).
fn antipodal(ids: (Vec<String>, Vec<String>), radius: f64) -> Vec<Aircraft> {
    let (on_a, on_b) = ids;
    let n = on_a.len() + on_b.len();
    on_a.into_iter()
        .zip(on_b)
        .flat_map(|(x, y)| [x, y])
        .enumerate()
        .map(|(i, id)| {
            let angle = std::f64::consts::TAU * i as f64 / n as f64;
            let (x, y) = (radius * angle.cos(), radius * angle.sin());
            Aircraft::new(id, [x, y], (-y).atan2(-x), [-x, -y])
        })
        .collect()
}

/// The first ids of the form `{stem}N` owned by `a` and by `b`, `per` of each.
fn ids(stem: &str, per: usize) -> (Vec<String>, Vec<String>) {
    let all = (0..).map(|i| format!("{stem}{i}"));
    let on = |who: &str| all.clone().filter(|v| shard::owner(["a", "b"], v) == Some(who)).take(per).collect();
    (on("a"), on("b"))
}

fn unix_now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_secs_f64()
}

/// Fly `fleet` for at most `steps` periods or until every streaming aircraft has arrived. Returns
/// the smallest gap (m) between any two footprints along the flown segments, and who answered.
async fn fly(c: &Session, prefix: &str, fleet: &mut [Aircraft], world: &WorldSpec, steps: usize) -> (f64, Vec<String>) {
    let commands = c.declare_subscriber(format!("{prefix}/vehicle/*/command")).await.unwrap();
    let errors = c.declare_subscriber(format!("{prefix}/vehicle/*/error")).await.unwrap();
    let dt = fleet[0].planner.dt;
    let (base, mut closest, mut by) = (unix_now(), f64::INFINITY, Vec::new());
    for k in 0..steps {
        if fleet.iter().all(|a| !a.streams || a.arrived.is_some()) {
            break;
        }
        let stamp = base + k as f64 * dt;
        let waiting: Vec<usize> = (0..fleet.len()).filter(|&i| fleet[i].streams || k == 0).collect();
        let mut answer: Vec<Option<Velocity>> = vec![None; fleet.len()];
        let t0 = Instant::now();
        while waiting.iter().any(|&i| answer[i].is_none()) {
            assert!(t0.elapsed() < Duration::from_secs(30), "step {k}: no command for some vehicle");
            for &i in waiting.iter().filter(|&&i| answer[i].is_none()) {
                c.put(format!("{prefix}/vehicle/{}/state", fleet[i].id), fleet[i].message(k as u64, stamp, world))
                    .await
                    .unwrap();
            }
            let resend = Instant::now() + Duration::from_secs(3);
            while waiting.iter().any(|&i| answer[i].is_none()) {
                if let Ok(e) = errors.try_recv()
                    && let Some(e) = e
                {
                    panic!("step {k}: {}", payload(&e));
                }
                let Ok(Ok(s)) = tokio::time::timeout_at(resend.into(), commands.recv_async()).await else { break };
                let v: Value = payload(&s);
                let id = s.key_expr().as_str().rsplit('/').nth(1).unwrap().to_string();
                let Some(i) = fleet.iter().position(|a| a.id == id) else { continue };
                if v["seq"].as_u64() == Some(k as u64) && answer[i].is_none() {
                    answer[i] = Some(serde_json::from_value(v["command"].clone()).unwrap());
                    by.push(v["instance"].as_str().unwrap().to_string());
                }
            }
        }
        let from: Vec<State> = fleet.iter().map(|a| a.state).collect();
        for (i, a) in fleet.iter_mut().enumerate() {
            // A quiet station's aircraft flew its one command and then brakes, as it announced.
            if let Some(command) = answer[i].or(if a.streams { None } else { Some(Velocity::ZERO) }) {
                let response = Response::new(&a.vehicle, dt, a.planner.envelope);
                a.state = response.step(&Pose::new(a.state), &command).state;
            }
            if a.arrived.is_none() && a.goal.distance(a.state.x, a.state.y) <= a.goal.radius {
                a.arrived = Some(k);
            }
        }
        for i in 0..fleet.len() {
            for j in i + 1..fleet.len() {
                let p = |s: &State| (s.x, s.y);
                let (d, _) = closest_between(p(&from[i]), p(&fleet[i].state), p(&from[j]), p(&fleet[j].state));
                let gap = d - fleet[i].vehicle.radius - fleet[j].vehicle.radius;
                if gap < closest {
                    closest = gap;
                    eprintln!("closest so far {gap:.3} m at step {k}: {} and {}", fleet[i].id, fleet[j].id);
                }
            }
        }
    }
    (closest, by)
}

/// The antipodal swap across two instances: four vehicles on a circle, each bound for the opposite
/// point, two planned by each instance. Flown alone, all four would meet in the middle.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn four_vehicles_on_two_instances_swap_sides_apart() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let (a, b, c) = two_instances("zf1").await;
    let mut fleet = antipodal(ids("uav", 2), 40.0);
    let (closest, by) = fly(&c, "zf1", &mut fleet, &WorldSpec::default(), 400).await;
    all_swapped("antipodal swap of 4 over two instances", &fleet, closest, &by, &a, &b);
    // Each instance planned around the other's vehicles by the intents it heard.
    assert!(
        a.stream_stats().intents > 0 && b.stream_stats().intents > 0,
        "{:?} / {:?}",
        a.stream_stats(),
        b.stream_stats()
    );
    close(c, a, b).await;
}

/// Two ground stations, each reporting its aircraft in a local frame of its own (origins 1.2 km
/// and 2 km from the test's, as two vehicles' home positions would be), fly head-on over two
/// instances: each instance must see the other aircraft where it is, not at its numbers in the
/// wrong frame (there, more than a kilometre off, it would be left out and the two would meet).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn vehicles_reported_in_different_local_frames_pass_apart() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let (a, b, c) = two_instances("zf4").await;
    let mut fleet = antipodal(ids("uav", 1), 60.0);
    fleet[0].frame = Some(Origin { lat: 47.4085, lon: 8.5456, alt: 0.0 });
    fleet[1].frame = Some(Origin { lat: 47.3905, lon: 8.5207, alt: 430.0 });
    let (closest, by) = fly(&c, "zf4", &mut fleet, &WorldSpec::default(), 400).await;
    all_swapped("head-on in two local frames", &fleet, closest, &by, &a, &b);
    close(c, a, b).await;
}

/// Every aircraft of a swap arrived, no two footprints touched, both instances planned; printed
/// with the closest approach and how often a plan stopped waiting for one it gave way to.
fn all_swapped(what: &str, fleet: &[Aircraft], closest: f64, by: &[String], a: &Transport, b: &Transport) {
    for v in fleet {
        assert!(v.arrived.is_some(), "{what}: {} did not arrive: at ({:.1}, {:.1})", v.id, v.state.x, v.state.y);
    }
    assert!(
        closest > 0.0,
        "{what}: two footprints touched: gap {closest:.3} m; {:?} / {:?}",
        a.stream_stats(),
        b.stream_stats()
    );
    assert!(by.iter().any(|i| i == "a") && by.iter().any(|i| i == "b"), "{what}: both instances planned: {by:?}");
    println!(
        "{what}: closest approach {closest:.3} m, arrivals {:?}, gave way late {} / {}",
        fleet.iter().map(|v| v.arrived).collect::<Vec<_>>(),
        a.stream_stats().gave_way_late,
        b.stream_stats().gave_way_late
    );
}

async fn close(c: Session, a: Transport, b: Transport) {
    c.close().await.unwrap();
    a.close().await;
    b.close().await;
}

/// A vehicle whose ground station sent one state and then fell silent, hovering on another's
/// straight way to its goal, planned by the other instance: the flying one goes round it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_quiet_vehicle_is_still_flown_around() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let (a, b, c) = two_instances("zf2").await;
    let (on_a, on_b) = ids("v", 1);
    let mut flyer = Aircraft::new(on_a[0].clone(), [0.0, 0.0], 0.0, [150.0, 0.0]);
    flyer.planner.mode = Mode::Nonholonomic;
    let mut parked = Aircraft::new(on_b[0].clone(), [75.0, 0.0], 0.0, [75.0, 0.0]);
    parked.streams = false;
    let mut fleet = [flyer, parked];
    let (closest, _) = fly(&c, "zf2", &mut fleet, &WorldSpec::default(), 300).await;
    assert!(
        fleet[0].arrived.is_some(),
        "the flyer did not arrive: at ({:.1}, {:.1})",
        fleet[0].state.x,
        fleet[0].state.y
    );
    assert!(closest > 0.0, "the flyer touched the quiet vehicle: gap {closest:.2} m");
    close(c, a, b).await;
}

/// The swap of two (head-on) and of eight through a real router, half of the vehicles planned by
/// each instance, both clients of zenohd (so is the ground station).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_and_eight_vehicles_swap_sides_through_a_router() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let port = free_port();
    let _router = zenohd(port);
    for (n, radius) in [(2, 60.0), (8, 60.0)] {
        let prefix = format!("zf3-{n}");
        let (a, b, c) = two_routed_instances(&prefix, port).await;
        let mut fleet = antipodal(ids("uav", n / 2), radius);
        let (closest, by) = fly(&c, &prefix, &mut fleet, &WorldSpec::default(), 600).await;
        all_swapped(&format!("antipodal swap of {n} through a router"), &fleet, closest, &by, &a, &b);
        close(c, a, b).await;
    }
}
