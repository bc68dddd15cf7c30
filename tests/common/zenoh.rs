//! zenoh helpers of the integration tests: loopback peers with explicit endpoints and multicast
//! scouting off, bounded waits, matched publishers and queriers.

use std::sync::Arc;
use std::time::{Duration, Instant};

use hybrid_dwa::api::{Engine, SimulateRequest, StateSpec};
use hybrid_dwa::server::zenoh::{self as hz, Settings, StateMessage, Transport};
use hybrid_dwa::server::{Config, Service};
use serde_json::Value;
use zenoh::Session;

pub const WAIT: Duration = Duration::from_secs(15);

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

pub fn endpoints(ports: &[u16]) -> String {
    serde_json::to_string(&ports.iter().map(|p| format!("tcp/127.0.0.1:{p}")).collect::<Vec<_>>()).unwrap()
}

/// A loopback-only peer: listens on `listen`, connects to `connect`, no multicast scouting.
pub fn zconfig(listen: &[u16], connect: &[u16]) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", r#""peer""#).unwrap();
    c.insert_json5("scouting/multicast/enabled", "false").unwrap();
    c.insert_json5("listen/endpoints", &endpoints(listen)).unwrap();
    c.insert_json5("connect/endpoints", &endpoints(connect)).unwrap();
    c
}

pub async fn instance(prefix: &str, id: &str, listen: u16, connect: &[u16]) -> (Arc<Service>, Transport) {
    instance_with(Settings { prefix: prefix.into(), instance: Some(id.into()), ..Settings::default() }, listen, connect)
        .await
}

/// An in-process instance with the given transport settings.
pub async fn instance_with(settings: Settings, listen: u16, connect: &[u16]) -> (Arc<Service>, Transport) {
    let svc = Service::new(Engine::default(), Config::default());
    let t = hz::start(svc.clone(), zconfig(&[listen], connect), settings).await.expect("zenoh transport starts");
    (svc, t)
}

pub async fn client(connect: &[u16]) -> Session {
    zenoh::open(zconfig(&[], connect)).await.unwrap()
}

/// Poll `cond` until it holds (bounded).
pub async fn until(what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < WAIT, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// A querier on `key`, once a queryable matches it (before that, gets come back empty).
pub async fn querier(s: &Session, key: &str) -> zenoh::query::Querier<'static> {
    let q = s.declare_querier(key.to_string()).timeout(Duration::from_secs(20)).await.unwrap();
    let listener = q.matching_listener().await.unwrap();
    if !q.matching_status().await.unwrap().matching() {
        tokio::time::timeout(WAIT, async {
            while let Ok(st) = listener.recv_async().await {
                if st.matching() {
                    return;
                }
            }
        })
        .await
        .unwrap_or_else(|_| panic!("no queryable matched {key}"));
    }
    q
}

/// One query: `Ok(reply payload)` or `Err(reply-error payload)`.
pub async fn ask(q: &zenoh::query::Querier<'_>, payload: impl Into<Vec<u8>>) -> Result<String, String> {
    let replies = q.get().payload(payload.into()).await.unwrap();
    let reply =
        tokio::time::timeout(WAIT, replies.recv_async()).await.expect("a reply in time").expect("one reply, not none");
    match reply.result() {
        Ok(s) => Ok(s.payload().try_to_string().unwrap().into_owned()),
        Err(e) => Err(e.payload().try_to_string().unwrap().into_owned()),
    }
}

/// A publisher on `key` once a subscriber matches it (before that, puts go nowhere).
pub async fn matched_publisher(s: &Session, key: &str) -> zenoh::pubsub::Publisher<'static> {
    let p = s.declare_publisher(key.to_string()).await.unwrap();
    let listener = p.matching_listener().await.unwrap();
    if !p.matching_status().await.unwrap().matching() {
        tokio::time::timeout(WAIT, async {
            while let Ok(st) = listener.recv_async().await {
                if st.matching() {
                    return;
                }
            }
        })
        .await
        .unwrap_or_else(|_| panic!("no subscriber matched {key}"));
    }
    p
}

/// A state message; the context rides along when `first`.
pub fn state_msg(req: &SimulateRequest, state: StateSpec, seq: u64, first: bool) -> String {
    let m = StateMessage {
        state,
        seq: Some(seq),
        stamp: None,
        context: None,
        origin: None,
        route: None,
        goal: first.then_some(req.goal),
        world: first.then(|| req.world.clone()),
        sensed: None,
        grid_update: None,
        vehicle: first.then(|| req.vehicle.clone()),
        planner: first.then(|| req.planner.clone()),
    };
    serde_json::to_string(&m).unwrap()
}

/// A value as it reads after the wire (serialised, then parsed like a received payload).
pub fn as_received<T: serde::Serialize>(v: &T) -> Value {
    serde_json::from_str(&serde_json::to_string(v).unwrap()).unwrap()
}

pub fn payload(s: &zenoh::sample::Sample) -> Value {
    serde_json::from_slice(&s.payload().to_bytes()).unwrap()
}

/// A child process killed (and reaped) when dropped.
pub struct Killed(pub std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A real zenoh router (zenohd, on `PATH` or in `$ZENOHD`; `.ci/run` installs it) on loopback
/// `port`, once it listens.
pub fn zenohd(port: u16) -> Killed {
    use std::process::{Command, Stdio};
    let bin = std::env::var("ZENOHD").unwrap_or_else(|_| "zenohd".into());
    let child = Command::new(&bin)
        .args(["--listen", &format!("tcp/127.0.0.1:{port}"), "--no-multicast-scouting"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start `{bin}` ({e}): install it with `cargo install zenohd --locked --version 1.10.2`, or set ZENOHD"));
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(20), "zenohd did not listen on {port}");
        std::thread::sleep(Duration::from_millis(50));
    }
    Killed(child)
}

/// A zenoh client of the router on `router`: everything it sends and hears goes through it.
pub fn client_config(router: u16) -> zenoh::Config {
    let mut c = zconfig(&[], &[router]);
    c.insert_json5("mode", r#""client""#).unwrap();
    c
}
