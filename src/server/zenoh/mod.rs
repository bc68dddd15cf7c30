//! The zenoh adapter (api/zenoh.md): queryables `<prefix>/plan` and `<prefix>/simulate` answering
//! exactly what HTTP answers, a per-vehicle state/command stream with coalescing, a liveliness token
//! per instance, and sharding of the stream over the live instances. Like HTTP it is a thin layer:
//! planning runs on the shared pool through [`Service::run`] with [`Source::Zenoh`], never on the
//! async runtime.
//!
//! - `queryables.rs`: request/reply.
//! - `messages.rs`: the stream's payloads.
//! - `stream.rs`: the vehicle streams over the transport-free store of `server/vehicles.rs`.
//! - `shard.rs`: who plans which vehicle (rendezvous hashing over the liveliness tokens).

pub mod messages;
pub mod queryables;
pub mod shard;
pub mod stream;

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use tokio::task::JoinHandle;
use zenoh::Session;
use zenoh::sample::SampleKind;

use super::Service;
use crate::api::{ApiError, Code};
pub use messages::{CommandMessage, IntentMessage, StateMessage};
pub use shard::Membership;
pub use stream::StreamStats;

/// What the transport needs besides zenoh's own configuration.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Key-expression prefix (`hdwa`): one or more chunks, no wildcards.
    pub prefix: String,
    /// This instance's id in `<prefix>/instance/<id>`; the session's zenoh id when `None`. Must be
    /// unique among the instances of one fleet, or they will plan the same vehicles.
    pub instance: Option<String>,
    /// Most vehicles whose context one instance keeps.
    pub max_vehicles: usize,
    /// A vehicle silent this long is forgotten (its context with it).
    pub vehicle_ttl: Duration,
    /// A state whose `stamp` is older than this (or as far ahead) is not planned.
    pub max_age: Duration,
    /// Most bytes of worlds the context store holds, over all vehicles.
    pub context_bytes: usize,
    /// After the set of live instances changes, how long an instance holds its commands (see
    /// [`Membership::unsettled_for`]).
    pub settle: Duration,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            prefix: "hdwa".into(),
            instance: None,
            max_vehicles: 1024,
            vehicle_ttl: Duration::from_secs(60),
            max_age: Duration::from_secs(1),
            context_bytes: 256 << 20,
            settle: Duration::from_millis(300),
        }
    }
}

/// zenoh's configuration for `hdwa serve`: zenoh's own JSON5 file if given, with `--zenoh-listen` /
/// `--zenoh-connect` endpoints replacing the file's. Without a file the session is closed to the
/// network: peer mode listening on loopback only, multicast scouting off. zenoh's own defaults
/// listen on every interface and announce themselves on the LAN, so anyone who could reach the
/// machine could publish states and commands for real vehicles; opening up is a decision the
/// operator writes down (a file, or `--zenoh-listen`), with TLS and access control where it matters.
pub fn config(file: Option<&Path>, listen: &[String], connect: &[String]) -> Result<zenoh::Config, ApiError> {
    let mut config = match file {
        Some(f) => zenoh::Config::from_file(f)
            .map_err(|e| ApiError::invalid("--zenoh-config", format!("cannot load {}: {e}", f.display())))?,
        None => closed(),
    };
    for (key, flag, eps) in
        [("listen/endpoints", "--zenoh-listen", listen), ("connect/endpoints", "--zenoh-connect", connect)]
    {
        if eps.is_empty() {
            continue;
        }
        let json = serde_json::to_string(eps).expect("strings serialise");
        config
            .insert_json5(key, &json)
            .map_err(|e| ApiError::invalid(flag, format!("bad endpoint in {eps:?}: {e}")))?;
    }
    Ok(config)
}

/// Peer mode on loopback, no multicast scouting: reachable from this machine only.
fn closed() -> zenoh::Config {
    let mut c = zenoh::Config::default();
    for (key, value) in
        [("mode", r#""peer""#), ("listen/endpoints", r#"["tcp/127.0.0.1:0"]"#), ("scouting/multicast/enabled", "false")]
    {
        c.insert_json5(key, value).expect("a fixed, valid setting");
    }
    c
}

/// Whether a liveliness token on `key` answers a query now.
async fn still_live(session: &Session, key: &str) -> bool {
    let Ok(replies) = session.liveliness().get(key).timeout(Duration::from_millis(500)).await else { return false };
    matches!(replies.recv_async().await, Ok(r) if r.result().is_ok())
}

/// A chunk (or `/`-separated chunks) usable inside a concrete key expression.
fn check_key_part(what: &str, s: &str, allow_slash: bool) -> Result<(), ApiError> {
    let bad = s.is_empty()
        || s.starts_with('/')
        || s.ends_with('/')
        || s.contains("//")
        || s.chars().any(|c| matches!(c, '*' | '$' | '#' | '?') || (c == '/' && !allow_slash));
    if bad {
        let shape = if allow_slash { "non-empty chunks separated by /" } else { "one non-empty chunk" };
        return Err(ApiError::invalid(
            what,
            format!("`{s}` is not a usable key-expression part: {shape}, without * $ # ?"),
        ));
    }
    Ok(())
}

/// The running transport. Keep it alive while serving; dropping it stops the tasks and, with the
/// last handle on the session, closes it. [`Transport::close`] does the same and waits.
pub struct Transport {
    session: Session,
    instance: String,
    members: Arc<Membership>,
    streams: Arc<stream::Streams>,
    tasks: Vec<JoinHandle<()>>,
    _token: zenoh::liveliness::LivelinessToken,
}

fn zerr(what: &str) -> impl Fn(zenoh::Error) -> ApiError + '_ {
    move |e| ApiError::new(Code::Internal, format!("zenoh: cannot {what}: {e}"))
}

/// Open a session with `config` and serve `svc` on it.
pub async fn start(svc: Arc<Service>, config: zenoh::Config, settings: Settings) -> Result<Transport, ApiError> {
    check_key_part("--zenoh-prefix", &settings.prefix, true)?;
    if let Some(id) = &settings.instance {
        check_key_part("--zenoh-instance", id, false)?;
    }
    let session = zenoh::open(config).await.map_err(zerr("open a session"))?;
    start_on(svc, session, settings).await
}

/// Serve `svc` on an open session (tests and embedders that manage the session themselves).
pub async fn start_on(svc: Arc<Service>, session: Session, settings: Settings) -> Result<Transport, ApiError> {
    let prefix = settings.prefix.clone();
    check_key_part("--zenoh-prefix", &prefix, true)?;
    let instance = settings.instance.clone().unwrap_or_else(|| session.zid().to_string());
    check_key_part("--zenoh-instance", &instance, false)?;
    let members = Arc::new(Membership::new(&instance));
    let mut tasks = Vec::new();

    // Membership first, with history, so that the first state already shards over the instances
    // that are up; then our own token, which the others see.
    let live = session
        .liveliness()
        .declare_subscriber(format!("{prefix}/instance/*"))
        .history(true)
        .await
        .map_err(zerr("subscribe to liveliness"))?;
    let token = session
        .liveliness()
        .declare_token(format!("{prefix}/instance/{instance}"))
        .await
        .map_err(zerr("declare the liveliness token"))?;
    {
        let members = members.clone();
        let head = format!("{prefix}/instance/");
        let session = session.clone();
        tasks.push(tokio::spawn(async move {
            while let Ok(sample) = live.recv_async().await {
                let key = sample.key_expr().as_str();
                let Some(id) = key.strip_prefix(&head) else { continue };
                match sample.kind() {
                    SampleKind::Put => members.join(id),
                    // A token's delete can come from a link that died while the instance is alive
                    // on another (a partitioned instance that has reconnected): ask before
                    // dropping it, or both would plan its vehicles.
                    SampleKind::Delete if still_live(&session, key).await => {
                        tracing::info!(instance = id, "zenoh: a token's delete arrived while it is still live; kept");
                        continue;
                    }
                    SampleKind::Delete => members.leave(id),
                }
                tracing::info!(instance = id, event = ?sample.kind(), live = ?members.live(), "zenoh planner instances");
            }
        }));
    }

    tasks
        .extend(queryables::declare(&session, &svc, &prefix, &instance).await.map_err(zerr("declare the queryables"))?);
    let (streams, stream_tasks) =
        stream::start(&session, &svc, &settings, members.clone()).await.map_err(zerr("subscribe to vehicle states"))?;
    tasks.extend(stream_tasks);

    tracing::info!(%prefix, %instance, zid = %session.zid(), "zenoh transport up");
    Ok(Transport { session, instance, members, streams, tasks, _token: token })
}

impl Transport {
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// This instance's id (`<prefix>/instance/<id>`).
    pub fn instance(&self) -> &str {
        &self.instance
    }

    /// The instances this one currently sees (itself included), sorted.
    pub fn live_instances(&self) -> Vec<String> {
        self.members.live()
    }

    /// Counters of the vehicle streams.
    pub fn stream_stats(&self) -> StreamStats {
        self.streams.stats()
    }

    /// Stop serving and close the session: the token disappears, and the other instances take this
    /// one's vehicles.
    pub async fn close(mut self) {
        for t in self.tasks.drain(..) {
            t.abort();
        }
        if let Err(e) = self.session.close().await {
            tracing::warn!("zenoh: closing the session: {e}");
        }
    }
}

impl Drop for Transport {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_file_the_session_is_closed_to_the_network() {
        let c = config(None, &[], &[]).unwrap();
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        let listen = c.get_json("listen/endpoints").unwrap();
        assert!(
            listen.contains("tcp/127.0.0.1:0") && !listen.contains("0.0.0.0") && !listen.contains("[::]"),
            "{listen}"
        );
        // An endpoint given on the command line is the operator opening up, and wins.
        let c = config(None, &["tcp/0.0.0.0:7447".into()], &[]).unwrap();
        assert!(c.get_json("listen/endpoints").unwrap().contains("0.0.0.0:7447"));
    }
}
