//! Streaming control: states on `<prefix>/vehicle/<id>/state`, commands (the /v1/plan reply plus
//! `seq`, `context` and `instance`) on `<prefix>/vehicle/<id>/command`, errors on
//! `<prefix>/vehicle/<id>/error`, and each vehicle's intent on `<prefix>/vehicle/<id>/intent`.
//!
//! The adapter between zenoh and the transport-free context store (`server/vehicles.rs`, where the
//! admission rules, the pending slot and the newest-answer bookkeeping live) and intent board
//! (`server/intents.rs`, the other vehicles each plan is made among):
//! - states and other instances' commands are parsed and filed on one intake thread, in arrival
//!   order, never on the async runtime; a context is checked with the engine before it is filed;
//! - plans run on the shared pool, one drain task per busy vehicle;
//! - a command is published once the membership has settled, only by the owner, only if the
//!   membership did not change while it was planned, for a state still fresh and newer than any
//!   answered (api/zenoh.md, "Scale-out").

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use tokio::task::JoinHandle;
use zenoh::Session;
use zenoh::bytes::Encoding;
use zenoh::sample::Sample;

use super::messages::{CommandMessage, ErrorMessage, IntentMessage, StateMessage};
use super::{Membership, Settings};
use crate::api::{ApiError, PlanReply, PlanRequest, StateSpec, parse, parse_about};
use crate::server::Service;
use crate::server::intents::{self, Board};
use crate::server::pool::{Lane, Source};
use crate::server::vehicles::{self, Bounds, Filed, Job, Store};
use crate::world::Announced;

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
    /// Plans not published: begun under another membership, or another instance had answered
    /// the same or a newer seq.
    pub superseded: u64,
    /// Intents taken from the stream (published by other instances or by anyone else).
    pub intents: u64,
    /// Intents refused as malformed.
    pub intents_refused: u64,
    /// Plans that gave way (`intents::Board::due`) and stopped waiting for a vehicle's new intent
    /// (after `GIVE_WAY_PERIODS`), planning against its older one.
    pub gave_way_late: u64,
}

pub struct Streams {
    svc: Arc<Service>,
    session: Session,
    prefix: String,
    members: Arc<Membership>,
    settle: Duration,
    store: Mutex<Store>,
    board: Mutex<Board>,
    states: AtomicU64,
    planned: AtomicU64,
    coalesced: AtomicU64,
    errors: AtomicU64,
    stale: AtomicU64,
    expired: AtomicU64,
    superseded: AtomicU64,
    intents: AtomicU64,
    intents_refused: AtomicU64,
    gave_way_late: AtomicU64,
    /// Woken whenever an intent or a state is filed (for plans giving way, `Board::due`).
    filed: tokio::sync::Notify,
}

enum Heard {
    State(Sample),
    Command(Sample),
    Intent(Sample),
}

/// Longest a plan waits for the vehicles it gives way to (`intents::Board::due`), in control
/// periods of the waiting vehicle (and never over a second). Waiting is the safe side: a vehicle
/// without a new command flies the path it announced, which the others avoid, while two plans made
/// at once are each checked against the other's old path only. But a vehicle whose planner froze
/// holds up the others this long, once (after that its intent is too old to be waited for). Two
/// periods were too few for a chain of eight plans, each among seven others, on 2 cores.
const GIVE_WAY_PERIODS: f64 = 5.0;

/// What an instance reads of another's command.
#[derive(serde::Deserialize)]
struct Answered {
    seq: Option<u64>,
    instance: String,
}

/// Subscribe to every vehicle's states and commands, start the intake thread that files them and
/// the sweeper that forgets quiet vehicles.
pub async fn start(
    session: &Session,
    svc: &Arc<Service>,
    settings: &Settings,
    members: Arc<Membership>,
) -> zenoh::Result<(Arc<Streams>, Vec<JoinHandle<()>>)> {
    let prefix = settings.prefix.clone();
    let bounds = Bounds {
        max_vehicles: settings.max_vehicles,
        ttl: settings.vehicle_ttl,
        max_age: settings.max_age,
        context_bytes: settings.context_bytes,
    };
    let streams = Arc::new(Streams {
        svc: svc.clone(),
        session: session.clone(),
        prefix: prefix.clone(),
        members,
        settle: settings.settle,
        store: Mutex::new(Store::new(bounds)),
        board: Mutex::new(Board::new(settings.max_vehicles, settings.vehicle_ttl)),
        states: AtomicU64::new(0),
        planned: AtomicU64::new(0),
        coalesced: AtomicU64::new(0),
        errors: AtomicU64::new(0),
        stale: AtomicU64::new(0),
        expired: AtomicU64::new(0),
        superseded: AtomicU64::new(0),
        intents: AtomicU64::new(0),
        intents_refused: AtomicU64::new(0),
        gave_way_late: AtomicU64::new(0),
        filed: tokio::sync::Notify::new(),
    });
    // zenoh's default handler is a bounded FIFO (256), and so is the channel to the intake thread:
    // if intake ever fell behind, zenoh would apply backpressure rather than buffer without bound.
    let states = session.declare_subscriber(format!("{prefix}/vehicle/*/state")).await?;
    let commands = session.declare_subscriber(format!("{prefix}/vehicle/*/command")).await?;
    let intents = session.declare_subscriber(format!("{prefix}/vehicle/*/intent")).await?;
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Heard>(256);
    let receive = tokio::spawn(async move {
        loop {
            let heard = tokio::select! {
                s = states.recv_async() => s.map(Heard::State),
                c = commands.recv_async() => c.map(Heard::Command),
                i = intents.recv_async() => i.map(Heard::Intent),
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
                    Heard::Intent(sample) => s.on_intent(&sample),
                }
            }
        })
        .map_err(|e| format!("cannot start the intake thread: {e}"))?;
    let s = streams.clone();
    let ttl = settings.vehicle_ttl;
    let sweep = tokio::spawn(async move {
        let mut tick = tokio::time::interval((ttl / 4).clamp(Duration::from_millis(50), Duration::from_secs(15)));
        loop {
            tick.tick().await;
            s.store().expire(Instant::now());
            s.board().expire(Instant::now());
        }
    });
    Ok((streams, vec![receive, sweep]))
}

/// The wall clock that stamps are read against, Unix seconds.
fn unix_now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

impl Streams {
    fn store(&self) -> std::sync::MutexGuard<'_, Store> {
        self.store.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn board(&self) -> std::sync::MutexGuard<'_, Board> {
        self.board.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn stats(&self) -> StreamStats {
        let (vehicles, context_bytes) = {
            let store = self.store();
            (store.vehicles(), store.bytes())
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
            intents: self.intents.load(Ordering::Relaxed),
            intents_refused: self.intents_refused.load(Ordering::Relaxed),
            gave_way_late: self.gave_way_late.load(Ordering::Relaxed),
        }
    }

    /// The refusal of a stamped state that has aged out, counted.
    fn too_old(&self, stamp: Option<f64>) -> Option<ApiError> {
        let e = vehicles::too_old(stamp, unix_now(), self.store().bounds().max_age)?;
        self.expired.fetch_add(1, Ordering::Relaxed);
        Some(e)
    }

    /// The vehicle id in `<prefix>/vehicle/<id><suffix>`.
    fn vehicle_of<'k>(&self, key: &'k str, suffix: &str) -> Option<&'k str> {
        key.strip_prefix(&self.prefix)?.strip_prefix("/vehicle/")?.strip_suffix(suffix)
    }

    /// File one received state (on the intake thread, in arrival order).
    fn on_state(self: &Arc<Self>, sample: &Sample) {
        self.states.fetch_add(1, Ordering::Relaxed);
        let key = sample.key_expr().as_str();
        let Some(id) = self.vehicle_of(key, "/state") else {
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
        let held = self.store().origin(id);
        let msg: StateMessage = match parse_about(&bytes, held) {
            Ok(m) => m,
            Err(e) => {
                // Echo the seq if the message got that far.
                let seq = serde_json::from_slice::<serde_json::Value>(&bytes).ok().and_then(|v| v.get("seq")?.as_u64());
                return refuse(e, seq);
            }
        };
        let seq = msg.seq;
        // The context parts are checked (outside the store's lock) before anything is stored.
        if msg.sets_context() {
            let (vehicle, planner) = self.store().check_basis(id, &msg);
            if let Err(e) = self.svc.engine.check_context(&vehicle, &planner, msg.world.as_ref()) {
                return refuse(e, seq);
            }
            if let Some(sensed) = &msg.sensed {
                if let Some(i) = sensed.iter().position(|o| !o.shape.is_sensed()) {
                    return refuse(
                        ApiError::invalid(
                            format!("sensed.{i}"),
                            "takes occupancy grids, scans and point sets only: drawn shapes go in `world`",
                        ),
                        seq,
                    );
                }
                let update = crate::api::WorldSpec { obstacles: sensed.clone(), bounds: None };
                if let Err(e) = self.svc.engine.check_context(&vehicle, &planner, Some(&update)) {
                    let field = e.field.as_deref().map(|f| f.replacen("world.obstacles", "sensed", 1));
                    return refuse(ApiError { field, ..e }, seq);
                }
            }
        }
        let filed = self.store().file(id, msg, owns, Instant::now(), unix_now());
        match filed {
            Filed::Refused(e) => {
                match e.field.as_deref() {
                    Some("seq") => self.stale.fetch_add(1, Ordering::Relaxed),
                    Some("stamp") => self.expired.fetch_add(1, Ordering::Relaxed),
                    _ => 0,
                };
                refuse(e, seq);
            }
            Filed::Kept => {}
            Filed::Waiting { replaced } => {
                if replaced {
                    self.coalesced.fetch_add(1, Ordering::Relaxed);
                }
            }
            Filed::Plan(job) => {
                tokio::spawn(self.clone().drain(id.to_string(), job));
            }
        }
        // A plan may be waiting for this vehicle's state (`Board::due`).
        self.filed.notify_waiters();
    }

    /// Another instance's command: remember the newest seq answered for the vehicle.
    fn on_command(&self, sample: &Sample) {
        let key = sample.key_expr().as_str();
        let Some(id) = self.vehicle_of(key, "/command") else {
            return;
        };
        if sample.payload().len() > self.svc.config.max_body_bytes {
            return;
        }
        let Ok(Answered { seq: Some(seq), instance }) = serde_json::from_slice(&sample.payload().to_bytes()) else {
            return;
        };
        if instance != self.members.me() {
            self.store().heard_answer(id, seq);
        }
    }

    /// Another vehicle's intent: file it on the board (an instance files its own as it publishes).
    fn on_intent(&self, sample: &Sample) {
        let Some(id) = self.vehicle_of(sample.key_expr().as_str(), "/intent") else { return };
        let refused = |why: &str| {
            self.intents_refused.fetch_add(1, Ordering::Relaxed);
            tracing::info!(vehicle = id, "intent refused: {why}");
        };
        if sample.payload().len() > self.svc.config.max_body_bytes {
            return refused("over the size cap");
        }
        let msg: IntentMessage = match parse(&sample.payload().to_bytes()) {
            Ok(m) => m,
            Err(e) => return refused(&e.to_string()),
        };
        if msg.instance.as_deref() == Some(self.members.me()) {
            return;
        }
        match msg.checked() {
            Ok(intent) => {
                if self.file_intent(id, intent, msg.origin) {
                    self.intents.fetch_add(1, Ordering::Relaxed);
                }
            }
            Err(e) => refused(&e.to_string()),
        }
    }

    /// File an intent (in the frame at `frame`) on the board, if newer than the one held, and wake
    /// the plans giving way.
    fn file_intent(&self, id: &str, intent: Announced, frame: Option<crate::geo::Origin>) -> bool {
        let taken = self.board().file(id, intent, frame, Instant::now());
        if taken {
            self.filed.notify_waiters();
        }
        taken
    }

    /// The paths of every other vehicle, for a plan of vehicle `id` from `state` at time `t`, once
    /// the vehicles it gives way to this cycle have announced (or a period has passed).
    async fn others(&self, id: &str, state: &StateSpec, t: f64, cx: &vehicles::Context) -> Vec<Announced> {
        let ([x, y], dt) = (state.position, cx.planner.dt);
        let reach = intents::reach(&cx.vehicle, &cx.planner);
        let speed = state.velocity.vx.hypot(state.velocity.vy);
        let until = tokio::time::Instant::now() + Duration::from_secs_f64((GIVE_WAY_PERIODS * dt).min(1.0));
        let frame = cx.origin;
        let cycle = intents::Cycle { me: id, vehicle: &cx.vehicle, frame, x, y, t, dt, speed };
        let heard = loop {
            let filed = self.filed.notified();
            let heard = self.store().heard(frame, x, y, reach);
            if self.board().due(&cycle, &heard).is_empty() {
                break heard;
            }
            if tokio::time::timeout_at(until, filed).await.is_err() {
                self.gave_way_late.fetch_add(1, Ordering::Relaxed);
                break self.store().heard(frame, x, y, reach);
            }
        };
        self.board().others(id, frame, &heard, x, y, reach)
    }

    /// Plan `job`, publish, then plan the newest pending state, until none is pending.
    async fn drain(self: Arc<Self>, id: String, mut job: Job) {
        loop {
            let cx = self.store().context(&id);
            let Job { state, seq, stamp, t } = job;
            let others = self.others(&id, &state, t, &cx).await;
            let (radius, dt) = (cx.vehicle.reach(), cx.planner.dt);
            let epoch = self.members.epoch();
            // A state that waited (for the pool, or behind the plan before it) may have aged out.
            let result = match self.too_old(stamp) {
                Some(e) => Err(e),
                None => {
                    self.svc
                        .run(Lane::Plan, Source::Zenoh, "zenoh/stream", move |engine, _, waited| {
                            // The world is copied here, on the worker, not on the runtime.
                            let near = others.iter().map(|i| i.on_clock(t)).collect();
                            let req = PlanRequest {
                                origin: cx.origin,
                                vehicle: cx.vehicle,
                                planner: cx.planner,
                                world: (*cx.world).clone(),
                                state,
                                goal: cx.goal,
                                route: cx.route,
                                evaluation: false,
                                stamp,
                                deadline: None,
                            };
                            let (mut reply, path) = engine.plan_among(&req, near)?;
                            // Counted along the whole route, passed waypoints included.
                            reply.waypoint = reply.waypoint.map(|k| k + cx.passed);
                            reply.computed_at = crate::server::unix_now();
                            reply.valid_until = reply.stamp.or(reply.computed_at).map(|t| t + dt);
                            reply.queued = Some(waited.as_secs_f64());
                            Ok((reply, path))
                        })
                        .await
                }
            };
            // Published once the view of who owns what has settled, only by the owner, for a
            // state still fresh and newer than any answered, and only if ownership did not change
            // while it was planned (another instance may have owned the vehicle then, and
            // answered newer states while this one was cut off). Anything else is dropped: the
            // next state is answered.
            while let Some(wait) = self.members.unsettled_for(self.settle) {
                tokio::time::sleep(wait).await;
            }
            let fresh = result.is_err() || self.too_old(stamp).is_none();
            let same_view = self.members.epoch() == epoch;
            let first = same_view && self.store().first_answer(&id, seq);
            if !first {
                self.superseded.fetch_add(1, Ordering::Relaxed);
            }
            if first && fresh && self.members.owns(&id) {
                match result {
                    Ok((reply, path)) => {
                        let intent = Announced::new(t, dt, path, radius);
                        // Filed and sent before the command, so that the others have it by the
                        // time the vehicle flies it.
                        self.file_intent(&id, intent.clone(), cx.origin);
                        self.publish_intent(&id, intent, cx.origin, seq).await;
                        self.publish_command(&id, &reply, seq, cx.version).await;
                    }
                    Err(e) => self.publish_error(&id, &e, seq),
                }
            }
            match self.store().finish(&id) {
                Some(next) => job = next,
                None => return,
            }
        }
    }

    async fn publish_command(&self, id: &str, reply: &PlanReply, seq: Option<u64>, context: Option<u64>) {
        let body = serde_json::to_string(&CommandMessage { reply, seq, context, instance: self.members.me() })
            .expect("command serialises");
        self.svc.metrics.request("zenoh/stream", 200);
        self.planned.fetch_add(1, Ordering::Relaxed);
        let key = format!("{}/vehicle/{id}/command", self.prefix);
        if let Err(e) = self.session.put(&key, body).encoding(Encoding::APPLICATION_JSON).await {
            tracing::warn!(%key, "zenoh: cannot publish: {e}");
        }
    }

    async fn publish_intent(&self, id: &str, intent: Announced, origin: Option<crate::geo::Origin>, seq: Option<u64>) {
        let path = intent.points.iter().map(|&(x, y)| [x, y]).collect();
        let msg = IntentMessage {
            stamp: intent.t_start,
            dt: intent.dt,
            radius: intent.radius,
            path,
            origin,
            seq,
            instance: Some(self.members.me().to_string()),
        };
        let key = format!("{}/vehicle/{id}/intent", self.prefix);
        if let Err(e) = self
            .session
            .put(&key, serde_json::to_string(&msg).expect("intent serialises"))
            .encoding(Encoding::APPLICATION_JSON)
            .await
        {
            tracing::warn!(%key, "zenoh: cannot publish: {e}");
        }
    }

    /// Errors are published from a task so that intake never waits on the network.
    fn publish_error(&self, id: &str, e: &ApiError, seq: Option<u64>) {
        self.svc.metrics.request("zenoh/stream", e.status());
        self.errors.fetch_add(1, Ordering::Relaxed);
        tracing::info!(vehicle = id, ?seq, "state refused: {e}");
        let body = serde_json::to_string(&ErrorMessage { error: e, seq, instance: self.members.me() })
            .expect("error serialises");
        let key = format!("{}/vehicle/{id}/error", self.prefix);
        let session = self.session.clone();
        tokio::spawn(async move {
            if let Err(e) = session.put(&key, body).encoding(Encoding::APPLICATION_JSON).await {
                tracing::warn!(%key, "zenoh: cannot publish: {e}");
            }
        });
    }
}
