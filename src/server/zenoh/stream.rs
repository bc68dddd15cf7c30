//! Streaming control: states on `<prefix>/vehicle/<id>/state`, commands (the /v1/plan reply plus
//! `seq` and `instance`) on `<prefix>/vehicle/<id>/command`, errors on `<prefix>/vehicle/<id>/error`.
//!
//! Rules (api/zenoh.md):
//! - A vehicle's context (world, goal, vehicle, planner) comes with its first state and may be
//!   replaced by any later one. Every instance stores the context of every vehicle it hears, owned or
//!   not, so that it can take a vehicle over the moment the vehicle's owner goes away.
//! - The store is bounded (`max_vehicles`) and forgets vehicles quiet for `vehicle_ttl`. When it is
//!   full of live vehicles a new one is refused (an `overloaded` error), so a flood of ids cannot push
//!   out the fleet already flying.
//! - At most one plan in flight per vehicle. States arriving meanwhile overwrite a single pending
//!   slot; when the plan finishes the newest of them is planned. A burst costs one slot, not a queue.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use tokio::task::JoinHandle;
use zenoh::Session;
use zenoh::bytes::Encoding;
use zenoh::sample::Sample;

use super::{Membership, Settings};
use crate::api::{ApiError, PlanReply, PlanRequest, StateSpec, WorldSpec, parse};
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::server::Service;
use crate::server::pool::Source;
use crate::vehicle::Vehicle;

/// The payload of `<prefix>/vehicle/<id>/state`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateMessage {
    pub state: StateSpec,
    /// Echoed in the command (or error) that answers this state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seq: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<Goal>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<WorldSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<Vehicle>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<PlannerParams>,
}

/// The payload of `<prefix>/vehicle/<id>/command`: the /v1/plan reply with two more fields.
#[derive(Serialize)]
pub struct CommandMessage<'a> {
    #[serde(flatten)]
    pub reply: &'a PlanReply,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seq: Option<u64>,
    /// The instance that planned it.
    pub instance: &'a str,
}

/// The payload of `<prefix>/vehicle/<id>/error`: the contract's error body with the same two fields.
#[derive(Serialize)]
struct ErrorMessage<'a> {
    error: &'a ApiError,
    #[serde(skip_serializing_if = "Option::is_none")]
    seq: Option<u64>,
    instance: &'a str,
}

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
    /// States refused for a seq not newer than one already taken (reordered or replayed).
    pub stale: u64,
}

type Job = (StateSpec, Option<u64>);

struct Entry {
    world: Option<Arc<WorldSpec>>,
    goal: Option<Goal>,
    vehicle: Vehicle,
    planner: PlannerParams,
    last_seen: Instant,
    /// A plan for this vehicle is in flight (a drain task runs); it picks up `pending` when done.
    busy: bool,
    pending: Option<Job>,
    /// The newest `seq` taken for planning: an older or repeated one is a reordered or replayed
    /// message, and answering it would command the vehicle from where it no longer is.
    newest_seq: Option<u64>,
}

pub struct Streams {
    svc: Arc<Service>,
    session: Session,
    prefix: String,
    members: Arc<Membership>,
    max_vehicles: usize,
    ttl: Duration,
    vehicles: Mutex<HashMap<String, Entry>>,
    states: AtomicU64,
    planned: AtomicU64,
    coalesced: AtomicU64,
    errors: AtomicU64,
    stale: AtomicU64,
}

/// Subscribe to every vehicle's states and start the sweeper that forgets quiet vehicles.
pub async fn start(session: &Session, svc: &Arc<Service>, settings: &Settings, members: Arc<Membership>) -> zenoh::Result<(Arc<Streams>, Vec<JoinHandle<()>>)> {
    let prefix = settings.prefix.clone();
    let streams = Arc::new(Streams {
        svc: svc.clone(),
        session: session.clone(),
        prefix: prefix.clone(),
        members,
        max_vehicles: settings.max_vehicles.max(1),
        ttl: settings.vehicle_ttl,
        vehicles: Mutex::new(HashMap::new()),
        states: AtomicU64::new(0),
        planned: AtomicU64::new(0),
        coalesced: AtomicU64::new(0),
        errors: AtomicU64::new(0),
        stale: AtomicU64::new(0),
    });
    // The default handler is a bounded FIFO (256): if this loop ever fell behind, zenoh would apply
    // backpressure rather than buffer without bound. The loop only parses and files states.
    let sub = session.declare_subscriber(format!("{prefix}/vehicle/*/state")).await?;
    let s = streams.clone();
    let receive = tokio::spawn(async move {
        while let Ok(sample) = sub.recv_async().await {
            s.on_state(&sample);
        }
    });
    let s = streams.clone();
    let sweep = tokio::spawn(async move {
        let period = (s.ttl / 4).clamp(Duration::from_millis(50), Duration::from_secs(15));
        let mut tick = tokio::time::interval(period);
        loop {
            tick.tick().await;
            let mut map = s.vehicles.lock().unwrap_or_else(|p| p.into_inner());
            s.expire(&mut map, Instant::now());
        }
    });
    Ok((streams, vec![receive, sweep]))
}

impl Streams {
    pub fn stats(&self) -> StreamStats {
        StreamStats {
            states: self.states.load(Ordering::Relaxed),
            planned: self.planned.load(Ordering::Relaxed),
            coalesced: self.coalesced.load(Ordering::Relaxed),
            errors: self.errors.load(Ordering::Relaxed),
            vehicles: self.vehicles.lock().unwrap_or_else(|p| p.into_inner()).len(),
            stale: self.stale.load(Ordering::Relaxed),
        }
    }

    /// Forget vehicles quiet for the ttl, except those with a plan in flight (their drain task
    /// still needs the entry; it goes at a later sweep).
    fn expire(&self, map: &mut HashMap<String, Entry>, now: Instant) {
        map.retain(|_, e| e.busy || now.duration_since(e.last_seen) < self.ttl);
    }

    fn on_state(self: &Arc<Self>, sample: &Sample) {
        self.states.fetch_add(1, Ordering::Relaxed);
        let key = sample.key_expr().as_str();
        let Some(id) = key.strip_prefix(&self.prefix).and_then(|k| k.strip_prefix("/vehicle/")).and_then(|k| k.strip_suffix("/state")) else {
            return;
        };
        // Only the owner answers, errors included; the others just keep the context.
        let owns = self.members.owns(id);
        // Checked before the payload is gathered out of zenoh's buffers into one allocation.
        if sample.payload().len() > self.svc.config.max_body_bytes {
            if owns {
                self.publish_error(id, &ApiError::too_large("body", "the state message is over the size cap"), None);
            }
            return;
        }
        let bytes = sample.payload().to_bytes();
        let msg: StateMessage = match parse(&bytes) {
            Ok(m) => m,
            Err(e) => {
                if owns {
                    // Echo the seq if the message got that far.
                    let seq = serde_json::from_slice::<serde_json::Value>(&bytes).ok().and_then(|v| v.get("seq")?.as_u64());
                    self.publish_error(id, &e, seq);
                }
                return;
            }
        };
        let now = Instant::now();
        let mut map = self.vehicles.lock().unwrap_or_else(|p| p.into_inner());
        if !map.contains_key(id) {
            if map.len() >= self.max_vehicles {
                self.expire(&mut map, now);
            }
            if map.len() >= self.max_vehicles {
                drop(map);
                if owns {
                    let text = format!("this instance already tracks {} vehicles: retry when one goes quiet", self.max_vehicles);
                    self.publish_error(id, &ApiError::new("overloaded", text), msg.seq);
                }
                return;
            }
            let fresh = Entry {
                world: None,
                goal: None,
                vehicle: Vehicle::default(),
                planner: PlannerParams::default(),
                last_seen: now,
                busy: false,
                pending: None,
                newest_seq: None,
            };
            map.insert(id.to_string(), fresh);
        }
        let e = map.get_mut(id).expect("inserted above");
        // A message with world and goal starts the context over (a restarted ground station may
        // count from 0 again); any other state must be newer than the newest one taken.
        let restart = msg.world.is_some() && msg.goal.is_some();
        if let (Some(seq), Some(newest), false) = (msg.seq, e.newest_seq, restart) {
            if seq <= newest {
                drop(map);
                self.stale.fetch_add(1, Ordering::Relaxed);
                if owns {
                    let text = format!(
                        "seq {seq} is not newer than {newest}, the newest state taken for vehicle `{id}`: \
                         states must carry increasing seq (send world and goal with a state to start over)"
                    );
                    self.publish_error(id, &ApiError::invalid("seq", text), Some(seq));
                }
                return;
            }
        }
        if msg.seq.is_some() {
            e.newest_seq = msg.seq;
        }
        e.last_seen = now;
        if let Some(w) = msg.world {
            e.world = Some(Arc::new(w));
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
            drop(map);
            let e = ApiError::invalid(field, format!("no {field} known for vehicle `{id}`: send world and goal with its first state (and again after an error naming them)"));
            self.publish_error(id, &e, msg.seq);
            return;
        }
        let job = (msg.state, msg.seq);
        if e.busy {
            if e.pending.replace(job).is_some() {
                self.coalesced.fetch_add(1, Ordering::Relaxed);
            }
            return;
        }
        e.busy = true;
        drop(map);
        tokio::spawn(self.clone().drain(id.to_string(), job));
    }

    /// Plan `job`, publish, then plan the newest pending state, until none is pending.
    async fn drain(self: Arc<Self>, id: String, mut job: Job) {
        loop {
            let req = {
                let map = self.vehicles.lock().unwrap_or_else(|p| p.into_inner());
                let e = map.get(&id).expect("busy entries are never removed");
                let world = e.world.clone().expect("checked before the job was filed");
                (world, e.goal.expect("checked"), e.vehicle.clone(), e.planner.clone())
            };
            let (state, seq) = job;
            let (world, goal, vehicle, planner) = req;
            let result = self
                .svc
                .run(Source::Zenoh, "zenoh/stream", move |engine, _| {
                    // The world is copied here, on the worker, not on the runtime.
                    let req = PlanRequest { vehicle, planner, world: (*world).clone(), state, goal, evaluation: false };
                    engine.plan(&req)
                })
                .await;
            // Ownership may have moved while the plan ran (an instance joined): the new owner
            // answers from now on, and a second command for the same state would race its own.
            if self.members.owns(&id) {
                match result {
                    Ok(reply) => self.publish_command(&id, &reply, seq).await,
                    Err(e) => self.publish_error(&id, &e, seq),
                }
            }
            let mut map = self.vehicles.lock().unwrap_or_else(|p| p.into_inner());
            let e = map.get_mut(&id).expect("busy entries are never removed");
            match e.pending.take() {
                Some(next) => job = next,
                None => {
                    e.busy = false;
                    return;
                }
            }
        }
    }

    async fn publish_command(&self, id: &str, reply: &PlanReply, seq: Option<u64>) {
        let body = serde_json::to_string(&CommandMessage { reply, seq, instance: self.members.me() }).expect("command serialises");
        self.svc.metrics.request("zenoh/stream", 200);
        self.planned.fetch_add(1, Ordering::Relaxed);
        let key = format!("{}/vehicle/{id}/command", self.prefix);
        if let Err(e) = self.session.put(&key, body).encoding(Encoding::APPLICATION_JSON).await {
            tracing::warn!(%key, "zenoh: cannot publish: {e}");
        }
    }

    /// Errors are published from a task so that the receive loop never waits on the network.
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
