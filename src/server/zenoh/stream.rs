//! Streaming control: states on `<prefix>/vehicle/<id>/state`, commands (the /v1/plan reply plus
//! `seq`, `context` and `instance`) on `<prefix>/vehicle/<id>/command`, errors on
//! `<prefix>/vehicle/<id>/error`.
//!
//! Rules (api/zenoh.md):
//! - A vehicle's context (world, goal, vehicle, planner) comes with its first state and may be
//!   replaced by any later one. Every instance stores the context of every vehicle it hears, owned or
//!   not, so that it can take a vehicle over the moment the vehicle's owner goes away. A context is
//!   checked before it is stored: a bad one is refused whole and the stored one stays.
//! - The store is bounded (`max_vehicles`, and `context_bytes` of worlds) and forgets vehicles quiet
//!   for `vehicle_ttl`. When it is full a new vehicle (or a larger world) is refused, so a flood of
//!   ids cannot push out the fleet already flying.
//! - Only fresh states are planned: `seq` must increase, a `stamp` must be within `max_age` of now
//!   (checked again when a waiting state is taken up), and a `context` version the state assumes
//!   must be the one stored.
//! - At most one plan in flight per vehicle. States arriving meanwhile overwrite a single pending
//!   slot; when the plan finishes the newest of them is planned. A burst costs one slot, not a queue.
//! - States are parsed and checked on one intake thread, in arrival order, never on the async
//!   runtime: a 4 MiB world takes milliseconds to parse and its polygons longer to check.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use tokio::task::JoinHandle;
use zenoh::Session;
use zenoh::bytes::Encoding;
use zenoh::sample::Sample;

use super::messages::{CommandMessage, ErrorMessage, StateMessage, world_bytes};
use super::{Membership, Settings};
use crate::api::{ApiError, PlanReply, PlanRequest, StateSpec, WorldSpec, parse};
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::server::Service;
use crate::server::pool::Source;
use crate::vehicle::Vehicle;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// States received (owned or not, good or bad).
    pub states: u64,
    /// Commands published by this instance.
    pub planned: u64,
    /// States overwritten in the pending slot before they could be planned.
    pub coalesced: u64,
    /// Errors published by this instance.
    pub errors: u64,
    /// Vehicles whose context is stored now.
    pub vehicles: usize,
    /// Bytes of worlds stored now (charged against the context budget).
    pub context_bytes: usize,
    /// States refused for a seq not newer than one already taken (reordered or replayed).
    pub stale: u64,
    /// States refused (or dropped while they waited) for a stamp past the maximum age.
    pub expired: u64,
    /// Plans not published because another instance had answered the same or a newer seq.
    pub superseded: u64,
}

struct Job {
    state: StateSpec,
    seq: Option<u64>,
    stamp: Option<f64>,
}

struct Entry {
    world: Option<Arc<WorldSpec>>,
    /// What `world` is charged against the budget.
    world_bytes: usize,
    goal: Option<Goal>,
    vehicle: Vehicle,
    planner: PlannerParams,
    /// The version the client gave with the stored context, if it gives versions.
    context: Option<u64>,
    last_seen: Instant,
    /// A plan for this vehicle is in flight (a drain task runs); it picks up `pending` when done.
    busy: bool,
    pending: Option<Job>,
    /// The newest `seq` taken for planning: an older or repeated one is a reordered or replayed
    /// message, and answering it would command the vehicle from where it no longer is.
    newest_seq: Option<u64>,
    /// The newest `seq` any instance has answered (heard on the command key, or published here).
    /// During a membership change two instances may both think they own a vehicle for a moment;
    /// neither publishes a command older than one the other has already published.
    newest_answered: Option<u64>,
}

impl Entry {
    fn new(now: Instant) -> Self {
        Entry {
            world: None,
            world_bytes: 0,
            goal: None,
            vehicle: Vehicle::default(),
            planner: PlannerParams::default(),
            context: None,
            last_seen: now,
            busy: false,
            pending: None,
            newest_seq: None,
            newest_answered: None,
        }
    }
}

/// The context store: every vehicle heard, and the world bytes they hold together.
#[derive(Default)]
struct Store {
    map: HashMap<String, Entry>,
    bytes: usize,
}

impl Store {
    /// Forget vehicles quiet for the ttl, except those with a plan in flight (their drain task
    /// still needs the entry; it goes at a later sweep).
    fn expire(&mut self, now: Instant, ttl: Duration) {
        let mut freed = 0;
        self.map.retain(|_, e| {
            let keep = e.busy || now.duration_since(e.last_seen) < ttl;
            if !keep {
                freed += e.world_bytes;
            }
            keep
        });
        self.bytes -= freed;
    }
}

pub struct Streams {
    svc: Arc<Service>,
    session: Session,
    prefix: String,
    members: Arc<Membership>,
    settings: Settings,
    store: Mutex<Store>,
    states: AtomicU64,
    planned: AtomicU64,
    coalesced: AtomicU64,
    errors: AtomicU64,
    stale: AtomicU64,
    expired: AtomicU64,
    superseded: AtomicU64,
}

/// Subscribe to every vehicle's states, start the intake thread that files them and the sweeper
/// that forgets quiet vehicles.
pub async fn start(session: &Session, svc: &Arc<Service>, settings: &Settings, members: Arc<Membership>) -> zenoh::Result<(Arc<Streams>, Vec<JoinHandle<()>>)> {
    let prefix = settings.prefix.clone();
    let mut settings = settings.clone();
    settings.max_vehicles = settings.max_vehicles.max(1);
    let streams = Arc::new(Streams {
        svc: svc.clone(),
        session: session.clone(),
        prefix: prefix.clone(),
        members,
        settings,
        store: Mutex::new(Store::default()),
        states: AtomicU64::new(0),
        planned: AtomicU64::new(0),
        coalesced: AtomicU64::new(0),
        errors: AtomicU64::new(0),
        stale: AtomicU64::new(0),
        expired: AtomicU64::new(0),
        superseded: AtomicU64::new(0),
    });
    // zenoh's default handler is a bounded FIFO (256), and so is the channel to the intake thread:
    // if intake ever fell behind, zenoh would apply backpressure rather than buffer without bound.
    let states = session.declare_subscriber(format!("{prefix}/vehicle/*/state")).await?;
    let commands = session.declare_subscriber(format!("{prefix}/vehicle/*/command")).await?;
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Heard>(256);
    let receive = tokio::spawn(async move {
        loop {
            let heard = tokio::select! {
                s = states.recv_async() => s.map(Heard::State),
                c = commands.recv_async() => c.map(Heard::Command),
            };
            let Ok(heard) = heard else { return };
            if tx.send(heard).await.is_err() {
                return;
            }
        }
    });
    let s = streams.clone();
    let runtime = tokio::runtime::Handle::current();
    // Ends when the receive task (and with it the channel's sender) goes.
    std::thread::Builder::new()
        .name("zenoh-intake".into())
        .spawn(move || {
            let _rt = runtime.enter();
            while let Some(heard) = rx.blocking_recv() {
                match heard {
                    Heard::State(sample) => s.on_state(&sample),
                    Heard::Command(sample) => s.on_command(&sample),
                }
            }
        })
        .map_err(|e| format!("cannot start the intake thread: {e}"))?;
    let s = streams.clone();
    let sweep = tokio::spawn(async move {
        let ttl = s.settings.vehicle_ttl;
        let mut tick = tokio::time::interval((ttl / 4).clamp(Duration::from_millis(50), Duration::from_secs(15)));
        loop {
            tick.tick().await;
            s.store.lock().unwrap_or_else(|p| p.into_inner()).expire(Instant::now(), ttl);
        }
    });
    Ok((streams, vec![receive, sweep]))
}

enum Heard {
    State(Sample),
    Command(Sample),
}

/// What an instance reads of another's command.
#[derive(serde::Deserialize)]
struct Answered {
    seq: Option<u64>,
    instance: String,
}

/// How old a state stamped `stamp` (Unix seconds) is now; negative if it is from the future.
fn age(stamp: f64) -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64()) - stamp
}

impl Streams {
    pub fn stats(&self) -> StreamStats {
        let (vehicles, context_bytes) = {
            let store = self.store.lock().unwrap_or_else(|p| p.into_inner());
            (store.map.len(), store.bytes)
        };
        StreamStats {
            states: self.states.load(Ordering::Relaxed),
            planned: self.planned.load(Ordering::Relaxed),
            coalesced: self.coalesced.load(Ordering::Relaxed),
            errors: self.errors.load(Ordering::Relaxed),
            vehicles,
            context_bytes,
            stale: self.stale.load(Ordering::Relaxed),
            expired: self.expired.load(Ordering::Relaxed),
            superseded: self.superseded.load(Ordering::Relaxed),
        }
    }

    /// The refusal of a state stamped too long ago (or ahead), if it is.
    fn too_old(&self, stamp: Option<f64>) -> Option<ApiError> {
        let age = age(stamp?);
        let max = self.settings.max_age.as_secs_f64();
        if age.abs() <= max {
            return None;
        }
        self.expired.fetch_add(1, Ordering::Relaxed);
        let when = if age > 0.0 { format!("{age:.3} s ago") } else { format!("{:.3} s in the future", -age) };
        Some(ApiError::invalid(
            "stamp",
            format!("the state was stamped {when}, past the maximum age of {max} s: send fresh states, from a synchronised clock"),
        ))
    }

    /// File one received state (on the intake thread, in arrival order).
    fn on_state(self: &Arc<Self>, sample: &Sample) {
        self.states.fetch_add(1, Ordering::Relaxed);
        let key = sample.key_expr().as_str();
        let Some(id) = key.strip_prefix(&self.prefix).and_then(|k| k.strip_prefix("/vehicle/")).and_then(|k| k.strip_suffix("/state")) else {
            return;
        };
        // Only the owner answers, errors included; the others just keep the context.
        let owns = self.members.owns(id);
        let refuse = |e: ApiError, seq: Option<u64>| {
            if owns {
                self.publish_error(id, &e, seq);
            }
        };
        // Checked before the payload is gathered out of zenoh's buffers into one allocation.
        if sample.payload().len() > self.svc.config.max_body_bytes {
            return refuse(ApiError::too_large("body", "the state message is over the size cap"), None);
        }
        let bytes = sample.payload().to_bytes();
        let msg: StateMessage = match parse(&bytes) {
            Ok(m) => m,
            Err(e) => {
                // Echo the seq if the message got that far.
                let seq = serde_json::from_slice::<serde_json::Value>(&bytes).ok().and_then(|v| v.get("seq")?.as_u64());
                return refuse(e, seq);
            }
        };
        if let Some(e) = self.too_old(msg.stamp) {
            return refuse(e, msg.seq);
        }
        if msg.sets_context()
            && let Err(e) = self.check_context(id, &msg)
        {
            return refuse(e, msg.seq);
        }
        let now = Instant::now();
        let mut store = self.store.lock().unwrap_or_else(|p| p.into_inner());
        if !store.map.contains_key(id) {
            if store.map.len() >= self.settings.max_vehicles {
                store.expire(now, self.settings.vehicle_ttl);
            }
            if store.map.len() >= self.settings.max_vehicles {
                drop(store);
                let text = format!("this instance already tracks {} vehicles: retry when one goes quiet", self.settings.max_vehicles);
                return refuse(ApiError::new("overloaded", text), msg.seq);
            }
            store.map.insert(id.to_string(), Entry::new(now));
        }
        let held = store.map[id].world_bytes;
        let e = store.map.get_mut(id).expect("inserted above");
        // A message with world and goal starts the context over (a restarted ground station may
        // count from 0 again); any other state must be newer than the newest one taken.
        let restart = msg.world.is_some() && msg.goal.is_some();
        if let (Some(seq), Some(newest), false) = (msg.seq, e.newest_seq, restart)
            && seq <= newest
        {
            drop(store);
            self.stale.fetch_add(1, Ordering::Relaxed);
            let text = format!(
                "seq {seq} is not newer than {newest}, the newest state taken for vehicle `{id}`: \
                 states must carry increasing seq (send world and goal with a state to start over)"
            );
            return refuse(ApiError::invalid("seq", text), Some(seq));
        }
        let new_bytes = msg.world.as_ref().map(world_bytes);
        if let Some(n) = new_bytes {
            let total = store.bytes - held + n;
            if total > self.settings.context_bytes {
                drop(store);
                let text = format!(
                    "the world needs {n} bytes and the context store holds {} of its {} for the fleet: \
                     send a smaller world, or raise --zenoh-context-mib",
                    total - n,
                    self.settings.context_bytes
                );
                return refuse(ApiError::too_large("world", text), msg.seq);
            }
            store.bytes = total;
        }
        let e = store.map.get_mut(id).expect("inserted above");
        if restart && msg.seq.is_some() && e.newest_answered >= msg.seq {
            // The ground station counts from the start again: so do the answers.
            e.newest_answered = None;
        }
        if msg.seq.is_some() {
            e.newest_seq = msg.seq;
        }
        e.last_seen = now;
        let sets_context = msg.sets_context();
        if sets_context {
            e.context = msg.context;
        }
        if let (Some(w), Some(n)) = (msg.world, new_bytes) {
            e.world = Some(Arc::new(w));
            e.world_bytes = n;
        }
        if let Some(g) = msg.goal {
            e.goal = Some(g);
        }
        if let Some(v) = msg.vehicle {
            e.vehicle = v;
        }
        if let Some(p) = msg.planner {
            e.planner = p;
        }
        if !owns {
            return;
        }
        let missing = match (&e.world, &e.goal) {
            (None, _) => Some("world"),
            (_, None) => Some("goal"),
            _ => None,
        };
        if let Some(field) = missing {
            drop(store);
            let text = format!("no {field} known for vehicle `{id}`: send world and goal with its first state (and again after an error naming them)");
            return refuse(ApiError::invalid(field, text), msg.seq);
        }
        if !sets_context
            && let Some(assumed) = msg.context
            && e.context != Some(assumed)
        {
            let held = e.context.map_or("none".to_string(), |c| c.to_string());
            drop(store);
            let text = format!("the state assumes context {assumed} but this instance holds {held} for vehicle `{id}`: resend world and goal with context {assumed}");
            return refuse(ApiError::invalid("context", text), msg.seq);
        }
        let job = Job { state: msg.state, seq: msg.seq, stamp: msg.stamp };
        if e.busy {
            if e.pending.replace(job).is_some() {
                self.coalesced.fetch_add(1, Ordering::Relaxed);
            }
            return;
        }
        e.busy = true;
        drop(store);
        tokio::spawn(self.clone().drain(id.to_string(), job));
    }

    /// Another instance's command: remember the newest seq answered for the vehicle.
    fn on_command(&self, sample: &Sample) {
        let key = sample.key_expr().as_str();
        let Some(id) = key.strip_prefix(&self.prefix).and_then(|k| k.strip_prefix("/vehicle/")).and_then(|k| k.strip_suffix("/command")) else {
            return;
        };
        if sample.payload().len() > self.svc.config.max_body_bytes {
            return;
        }
        let Ok(Answered { seq: Some(seq), instance }) = serde_json::from_slice(&sample.payload().to_bytes()) else { return };
        if instance == self.members.me() {
            return;
        }
        let mut store = self.store.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(e) = store.map.get_mut(id) {
            e.newest_answered = e.newest_answered.max(Some(seq));
        }
    }

    /// Whether `seq` is already answered (here or by another instance); marks it answered if not.
    fn first_answer(&self, id: &str, seq: Option<u64>) -> bool {
        let Some(seq) = seq else { return true };
        let mut store = self.store.lock().unwrap_or_else(|p| p.into_inner());
        let Some(e) = store.map.get_mut(id) else { return true };
        if e.newest_answered.is_some_and(|n| n >= seq) {
            self.superseded.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        e.newest_answered = Some(seq);
        true
    }

    /// The message's context parts, checked against what they replace (a planner is checked
    /// against the vehicle it will fly).
    fn check_context(&self, id: &str, msg: &StateMessage) -> Result<(), ApiError> {
        let (vehicle, planner) = {
            let store = self.store.lock().unwrap_or_else(|p| p.into_inner());
            let stored = store.map.get(id);
            let vehicle = msg.vehicle.clone().or_else(|| stored.map(|e| e.vehicle.clone())).unwrap_or_default();
            let planner = msg.planner.clone().or_else(|| stored.map(|e| e.planner.clone())).unwrap_or_default();
            (vehicle, planner)
        };
        self.svc.engine.check_context(&vehicle, &planner, msg.world.as_ref())
    }

    /// Plan `job`, publish, then plan the newest pending state, until none is pending.
    async fn drain(self: Arc<Self>, id: String, mut job: Job) {
        loop {
            let (world, goal, vehicle, planner, context) = {
                let store = self.store.lock().unwrap_or_else(|p| p.into_inner());
                let e = store.map.get(&id).expect("busy entries are never removed");
                let world = e.world.clone().expect("checked before the job was filed");
                (world, e.goal.expect("checked"), e.vehicle.clone(), e.planner.clone(), e.context)
            };
            let Job { state, seq, stamp } = job;
            let epoch = self.members.epoch();
            // A state that waited (for the pool, or behind the plan before it) may have aged out.
            let result = match self.too_old(stamp) {
                Some(e) => Err(e),
                None => {
                    self.svc
                        .run(Source::Zenoh, "zenoh/stream", move |engine, _| {
                            // The world is copied here, on the worker, not on the runtime.
                            let req = PlanRequest { vehicle, planner, world: (*world).clone(), state, goal, evaluation: false };
                            engine.plan(&req)
                        })
                        .await
                }
            };
            // Ownership may have moved while the plan ran (an instance joined): the new owner
            // answers from now on, and a second command for the same state would race its own.
            // Published once the view of who owns what has settled, only by the owner, for a
            // state still fresh and newer than any answered, and only if ownership did not change
            // while it was planned (another instance may have owned the vehicle then, and
            // answered newer states while this one was cut off). Anything else is dropped: the
            // next state is answered.
            while let Some(wait) = self.members.unsettled_for(self.settings.settle) {
                tokio::time::sleep(wait).await;
            }
            let fresh = result.is_err() || self.too_old(stamp).is_none();
            let same_view = self.members.epoch() == epoch;
            if !same_view {
                self.superseded.fetch_add(1, Ordering::Relaxed);
            }
            if same_view && self.members.owns(&id) && fresh && self.first_answer(&id, seq) {
                match result {
                    Ok(reply) => self.publish_command(&id, &reply, seq, context).await,
                    Err(e) => self.publish_error(&id, &e, seq),
                }
            }
            let mut store = self.store.lock().unwrap_or_else(|p| p.into_inner());
            let e = store.map.get_mut(&id).expect("busy entries are never removed");
            match e.pending.take() {
                Some(next) => job = next,
                None => {
                    e.busy = false;
                    return;
                }
            }
        }
    }

    async fn publish_command(&self, id: &str, reply: &PlanReply, seq: Option<u64>, context: Option<u64>) {
        let body = serde_json::to_string(&CommandMessage { reply, seq, context, instance: self.members.me() }).expect("command serialises");
        self.svc.metrics.request("zenoh/stream", 200);
        self.planned.fetch_add(1, Ordering::Relaxed);
        let key = format!("{}/vehicle/{id}/command", self.prefix);
        if let Err(e) = self.session.put(&key, body).encoding(Encoding::APPLICATION_JSON).await {
            tracing::warn!(%key, "zenoh: cannot publish: {e}");
        }
    }

    /// Errors are published from a task so that intake never waits on the network.
    fn publish_error(&self, id: &str, e: &ApiError, seq: Option<u64>) {
        self.svc.metrics.request("zenoh/stream", e.status());
        self.errors.fetch_add(1, Ordering::Relaxed);
        tracing::info!(vehicle = id, ?seq, "state refused: {e}");
        let body = serde_json::to_string(&ErrorMessage { error: e, seq, instance: self.members.me() }).expect("error serialises");
        let key = format!("{}/vehicle/{id}/error", self.prefix);
        let session = self.session.clone();
        tokio::spawn(async move {
            if let Err(e) = session.put(&key, body).encoding(Encoding::APPLICATION_JSON).await {
                tracing::warn!(%key, "zenoh: cannot publish: {e}");
            }
        });
    }
}
