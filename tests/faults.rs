//! Faults survived, with real processes: two `hdwa serve` instances and a fleet of six vehicles
//! streaming stamped states through a real zenoh router (zenohd, on `PATH` or in `$ZENOHD`;
//! `.ci/run` installs it).
//!
//! - One instance killed with SIGKILL mid-stream: no close message, but the kernel closes its
//!   sockets, so the others notice at once.
//! - One instance frozen with SIGSTOP (a hung process, or a host cut off the network): its sockets
//!   stay open and only zenoh's lease on its links tells the others, then it is thawed and must
//!   not answer the states it held while frozen.
//! - The router killed and started again, with everyone its client.

mod common;

use std::collections::HashMap;
use std::process::{Child, Command};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::zenoh::{Killed, free_port, payload, zenohd};
use serde_json::json;

/// The lease the instances announce (zenoh's default is 10 s; shorter keeps the test short).
const LEASE: Duration = Duration::from_secs(3);
const PERIOD: Duration = Duration::from_millis(100);

/// The three faults are staged one at a time. Side by side they ran six instances planning six
/// vehicles each among the others at 10 Hz, three routers and three stations on 2 cores, and the
/// frozen instance's takeover, normally 3.3-3.8 s, once took 4.07 s against the lease plus 1 s:
/// the test then measured the machine, not the lease.
static ONE_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

/// A zenoh config file for the instances: `peer` (they may also link to each other directly,
/// having met at the router) or `client` (everything goes through the router).
fn zenoh_config(dir: &std::path::Path, mode: &str) -> String {
    let path = dir.join(format!("{mode}.json5"));
    let lease = LEASE.as_millis();
    std::fs::write(&path, format!("{{ mode: '{mode}', scouting: {{ multicast: {{ enabled: false }} }}, transport: {{ link: {{ tx: {{ lease: {lease} }} }} }} }}\n")).unwrap();
    path.to_str().unwrap().to_string()
}

fn planner(prefix: &str, id: &str, config: &str, router: u16) -> Killed {
    let ep = format!("tcp/127.0.0.1:{router}");
    let (child, _) = common::spawn_hdwa(&[
        "serve",
        "--http",
        "127.0.0.1:0",
        "--zenoh-config",
        config,
        "--zenoh-connect",
        &ep,
        "--zenoh-prefix",
        prefix,
        "--zenoh-instance",
        id,
    ]);
    Killed(child)
}

fn signal(child: &Child, sig: &str) {
    // The shell's own kill: no procps package needed.
    let ok = Command::new("sh").args(["-c", &format!("kill {sig} {}", child.id())]).status().unwrap().success();
    assert!(ok, "kill {sig} failed");
}

/// No command answered a state sent more than the maximum age (1 s) before it arrived, and per
/// vehicle the answered seq never went back (`strict`: nor repeated).
fn none_stale(st: &Station, fleet: &[String], strict: bool) {
    let sent = st.sent.lock().unwrap().clone();
    for v in fleet {
        let cmds = st.commands(v);
        let ordered = cmds.windows(2).all(|w| if strict { w[0].seq < w[1].seq } else { w[0].seq <= w[1].seq });
        assert!(
            ordered,
            "{v}: answered seq went back{}: {:?}",
            if strict { " or repeated" } else { "" },
            cmds.iter().map(|c| c.seq).collect::<Vec<_>>()
        );
        for c in &cmds {
            let age = c.at - sent[&c.seq];
            assert!(
                age <= Duration::from_secs(1),
                "{v}: seq {} answered by {} {age:?} after it was sent",
                c.seq,
                c.instance
            );
        }
    }
}

/// Every vehicle b owned was commanded by a within the lease plus 1 s of b's fault at `since`.
fn a_took_over_within_the_lease(st: &Station, fleet: &[String], since: Instant, fault: &str) {
    let owned_by_b: Vec<&String> =
        fleet.iter().filter(|v| hybrid_dwa::server::zenoh::shard::owner(["a", "b"], v) == Some("b")).collect();
    assert!(!owned_by_b.is_empty());
    for v in owned_by_b {
        let first = st.commands(v).into_iter().find(|c| c.at > since && c.instance == "a").expect("a took over");
        let gap = first.at - since;
        eprintln!("{v}: commanded again by a {gap:?} after b {fault} (lease {LEASE:?})");
        assert!(gap <= LEASE + Duration::from_secs(1), "{v}: {gap:?} without commands, past the lease plus 1 s");
    }
}

fn unix_now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_secs_f64()
}

/// One command as the ground station saw it.
#[derive(Clone, Debug)]
struct Seen {
    seq: u64,
    instance: String,
    at: Instant,
}

/// A ground station streaming stamped states for `fleet` every PERIOD, and what came back.
struct Station {
    log: Arc<Mutex<HashMap<String, Vec<Seen>>>>,
    sent: Arc<Mutex<HashMap<u64, Instant>>>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    _session: zenoh::Session,
}

impl Station {
    async fn start(prefix: &str, router: u16, mode: &str, fleet: &[String]) -> Station {
        let mut config = common::zenoh::zconfig(&[], &[router]);
        config.insert_json5("mode", &format!("'{mode}'")).unwrap();
        let session = zenoh::open(config).await.unwrap();
        let log: Arc<Mutex<HashMap<String, Vec<Seen>>>> = Arc::default();
        let sent: Arc<Mutex<HashMap<u64, Instant>>> = Arc::default();
        let sub = session.declare_subscriber(format!("{prefix}/vehicle/*/command")).await.unwrap();
        let l = log.clone();
        let collect = tokio::spawn(async move {
            while let Ok(s) = sub.recv_async().await {
                let v = payload(&s);
                let id = s.key_expr().as_str().split('/').nth(2).unwrap().to_string();
                let seen = Seen {
                    seq: v["seq"].as_u64().unwrap(),
                    instance: v["instance"].as_str().unwrap().into(),
                    at: Instant::now(),
                };
                l.lock().unwrap().entry(id).or_default().push(seen);
            }
        });
        let req = hybrid_dwa::scenarios::by_name("aligned").unwrap().request;
        let (s, fleet, prefix, st) = (session.clone(), fleet.to_vec(), prefix.to_string(), sent.clone());
        let stream = tokio::spawn(async move {
            let mut tick = tokio::time::interval(PERIOD);
            for seq in 0u64.. {
                tick.tick().await;
                st.lock().unwrap().insert(seq, Instant::now());
                for (i, v) in fleet.iter().enumerate() {
                    // Side by side, 20 m apart (each plans among the others, which must not overlap).
                    let mut state = req.start;
                    state.position[1] += 20.0 * i as f64;
                    // The context rides along every second, so that an instance that missed it
                    // (it was cut off) has it again soon.
                    let mut m = json!({ "seq": seq, "stamp": unix_now(), "state": state });
                    if seq % 10 == 0 {
                        m["world"] = json!(req.world);
                        m["goal"] = json!(req.goal);
                    }
                    let _ = s.put(format!("{prefix}/vehicle/{v}/state"), m.to_string()).await;
                }
            }
        });
        Station { log, sent, tasks: vec![collect, stream], _session: session }
    }

    fn commands(&self, vehicle: &str) -> Vec<Seen> {
        self.log.lock().unwrap().get(vehicle).cloned().unwrap_or_default()
    }

    /// Wait until every vehicle got a command after `since`; returns who answered each, last.
    async fn all_answered_after(&self, fleet: &[String], since: Instant, within: Duration) -> Vec<String> {
        let t0 = Instant::now();
        loop {
            let last: Vec<Option<String>> = fleet
                .iter()
                .map(|v| self.commands(v).into_iter().rfind(|c| c.at > since).map(|c| c.instance))
                .collect();
            if last.iter().all(Option::is_some) {
                return last.into_iter().map(Option::unwrap).collect();
            }
            assert!(
                t0.elapsed() < within,
                "no command after the event within {within:?} for {:?}",
                fleet.iter().zip(&last).filter(|(_, l)| l.is_none()).map(|(v, _)| v).collect::<Vec<_>>()
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
}

impl Drop for Station {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

fn fleet() -> Vec<String> {
    (0..6).map(|i| format!("uav{i}")).collect()
}

/// Until every vehicle is answered, and both instances are answering some.
async fn warm_up(st: &Station, fleet: &[String]) {
    let t0 = Instant::now();
    loop {
        let by = st.all_answered_after(fleet, Instant::now(), Duration::from_secs(30)).await;
        if by.iter().any(|i| i == "a") && by.iter().any(|i| i == "b") {
            return;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "the instances never shared the fleet: {by:?}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_instance_hands_its_vehicles_over_within_the_lease() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let dir = std::env::temp_dir().join(format!("hdwa-faults-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = zenoh_config(&dir, "peer");
    let router = free_port();
    let _zenohd = zenohd(router);
    let _a = planner("k1", "a", &config, router);
    let mut b = planner("k1", "b", &config, router);
    let fleet = fleet();
    let st = Station::start("k1", router, "peer", &fleet).await;
    warm_up(&st, &fleet).await;

    // SIGKILL: no close message; the router notices only when the lease on b's link runs out.
    let killed = Instant::now();
    b.0.kill().unwrap();
    let by = st.all_answered_after(&fleet, killed + Duration::from_millis(200), LEASE + Duration::from_secs(10)).await;
    assert!(by.iter().all(|i| i == "a"), "{by:?}");
    a_took_over_within_the_lease(&st, &fleet, killed, "was killed");
    tokio::time::sleep(Duration::from_secs(1)).await;
    none_stale(&st, &fleet, true);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_frozen_instance_is_replaced_within_the_lease_and_answers_nothing_stale_when_thawed() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let dir = std::env::temp_dir().join(format!("hdwa-faults-stop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Clients of the router, the layout api/zenoh.md advises: as peers, which also link to each
    // other directly, the thawed instance stopped hearing states in about 1 run in 15 (zenoh's
    // lease ran out on one side of a peer-to-peer link only; api/zenoh.md, "Seen failing").
    let config = zenoh_config(&dir, "client");
    let router = free_port();
    let _zenohd = zenohd(router);
    let _a = planner("k3", "a", &config, router);
    let b = planner("k3", "b", &config, router);
    let fleet = fleet();
    let st = Station::start("k3", router, "client", &fleet).await;
    warm_up(&st, &fleet).await;

    let frozen = Instant::now();
    signal(&b.0, "-STOP");
    st.all_answered_after(&fleet, frozen + LEASE, LEASE + Duration::from_secs(10)).await;
    a_took_over_within_the_lease(&st, &fleet, frozen, "froze");
    // Thawed, b finds states seconds old in its buffers: refused by their stamps, never answered.
    signal(&b.0, "-CONT");
    let thawed = Instant::now();
    tokio::time::sleep(Duration::from_secs(2)).await;
    warm_up(&st, &fleet).await;
    eprintln!("b back to planning its share {:?} after it was thawed", thawed.elapsed());
    none_stale(&st, &fleet, false);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_fleet_resumes_after_the_router_is_killed_and_restarted() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let dir = std::env::temp_dir().join(format!("hdwa-faults-router-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Clients: every link goes through the router, so its death cuts everyone off.
    let config = zenoh_config(&dir, "client");
    let router = free_port();
    let mut zenohd_1 = zenohd(router);
    let _a = planner("k2", "a", &config, router);
    let _b = planner("k2", "b", &config, router);
    let fleet = fleet();
    let st = Station::start("k2", router, "client", &fleet).await;
    warm_up(&st, &fleet).await;

    zenohd_1.0.kill().unwrap();
    let _ = zenohd_1.0.wait();
    let down = Instant::now();
    tokio::time::sleep(Duration::from_secs(2)).await;
    // While the router is down nothing can be answered.
    let during: usize =
        fleet.iter().map(|v| st.commands(v).iter().filter(|c| c.at > down + Duration::from_millis(500)).count()).sum();
    assert_eq!(during, 0);
    let _zenohd_2 = zenohd(router);
    let back = Instant::now();
    // zenoh retries its connect endpoints (1 s, doubling to 4 s): instances and station come back
    // by themselves, and once the tokens have met again both instances plan their share.
    st.all_answered_after(&fleet, back, Duration::from_secs(30)).await;
    eprintln!("every vehicle commanded again {:?} after the router came back", back.elapsed());
    warm_up(&st, &fleet).await;
}
