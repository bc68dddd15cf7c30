//! `hdwa serve`: the HTTP service (axum) and, beside it, the zenoh transport; both thin adapters over
//! [`crate::api::Engine`] that share two bounded planning pools, one per [`Lane`]: single plans and
//! whole flights.

pub mod connections;
pub mod http;
pub mod intents;
pub mod metrics;
pub mod pool;
pub mod vehicles;
pub mod zenoh;

use std::sync::Arc;
use std::time::Duration;

use crate::api::{ApiError, Code, Engine};
use metrics::Metrics;
pub use pool::Lane;
use pool::{CancelOnDrop, Pool, Source};

/// Service settings with safe defaults; every one is a flag of `hdwa serve`.
#[derive(Clone, Debug)]
pub struct Config {
    /// Threads and queue places of each lane's pool.
    pub workers: usize,
    pub queue: usize,
    /// Largest share of the pool one transport may hold, 0..=1.
    pub source_share: f64,
    pub max_body_bytes: usize,
    pub deadline: Duration,
    pub token: Option<String>,
    /// `/metrics` takes the token too (it tells who is loading the service, and how).
    pub metrics_need_token: bool,
    pub cors_origin: Option<String>,
    /// Most HTTP connections open at once; more wait in the listen backlog.
    pub max_connections: usize,
    /// Longest wait for a request head, and for the body once a pool place is held.
    pub read_timeout: Duration,
}

impl Default for Config {
    fn default() -> Self {
        let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
        Config {
            workers,
            queue: 4 * workers,
            source_share: 0.75,
            max_body_bytes: 8 << 20,
            deadline: Duration::from_secs(60),
            token: None,
            metrics_need_token: false,
            cors_origin: None,
            max_connections: 256,
            read_timeout: Duration::from_secs(10),
        }
    }
}

/// What every transport shares.
pub struct Service {
    pub engine: Engine,
    /// Single planning cycles, and whole flights (simulations, fleets), each on threads of its own.
    pub plans: Arc<Pool>,
    pub flights: Arc<Pool>,
    pub metrics: Metrics,
    pub config: Config,
}

impl Service {
    pub fn new(engine: Engine, config: Config) -> Arc<Service> {
        let plans = Pool::new(Lane::Plan, config.workers, config.queue, config.source_share);
        let flights = Pool::new(Lane::Flight, config.workers, config.queue, config.source_share);
        Arc::new(Service { engine, plans, flights, metrics: Metrics::default(), config })
    }

    pub fn pool(&self, lane: Lane) -> &Arc<Pool> {
        match lane {
            Lane::Plan => &self.plans,
            Lane::Flight => &self.flights,
        }
    }

    /// Reserve a place on `lane`'s pool for `source`, or the contract's `overloaded` error at once.
    pub fn admit(&self, lane: Lane, source: Source) -> Result<pool::Slot, ApiError> {
        self.pool(lane).reserve(source).map_err(|_| overloaded())
    }

    /// Run `work` on `lane`'s pool with the deadline; the flag handed to `work` is set if the caller
    /// gives up. `work` also gets how long it waited for a thread.
    pub async fn run<T: Send + 'static>(
        self: &Arc<Self>,
        lane: Lane,
        source: Source,
        route: &'static str,
        work: impl FnOnce(&Engine, &std::sync::atomic::AtomicBool, Duration) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let slot = self.admit(lane, source)?;
        self.run_in(slot, route, work).await
    }

    /// [`run`](Self::run) in a place reserved beforehand with [`admit`](Self::admit).
    pub async fn run_in<T: Send + 'static>(
        self: &Arc<Self>,
        slot: pool::Slot,
        route: &'static str,
        work: impl FnOnce(&Engine, &std::sync::atomic::AtomicBool, Duration) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let cancel = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let _guard = CancelOnDrop(cancel.clone());
        let me = self.clone();
        let lane = slot.lane();
        let began = std::time::Instant::now();
        let rx = slot
            .submit(move || {
                let waited = began.elapsed();
                me.metrics.waited(lane, waited.as_secs_f64());
                // A job whose caller gave up while it queued (deadline, disconnect) never starts.
                if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                    return Err(ApiError::new(Code::Timeout, "the caller gave up before the job started"));
                }
                let started = std::time::Instant::now();
                let r = work(&me.engine, &cancel, waited);
                // Only a reply computed counts: a job that refused its request (invalid, over a cap,
                // stale after its wait, stopped at the deadline) computed no plan. The wait for a
                // thread has a histogram of its own.
                if r.is_ok() {
                    me.metrics.work(route, started.elapsed().as_secs_f64());
                }
                r
            })
            .map_err(|_| overloaded())?;
        match tokio::time::timeout(self.config.deadline, rx).await {
            Ok(Ok(Ok(r))) => r,
            Ok(Ok(Err(panic))) => {
                Err(ApiError::new(Code::Internal, format!("the planner failed on this request: {panic}")))
            }
            Ok(Err(_)) => Err(ApiError::new(Code::Internal, "the planning worker went away")),
            Err(_) => Err(ApiError::new(
                Code::Timeout,
                format!("the request took longer than the deadline of {:?}", self.config.deadline),
            )),
        }
    }
}

/// One plan as both transports run it: refused if it waited longer than its deadline for a thread
/// (its state is stale by then), else planned and stamped with when and after how long a wait.
pub fn plan_job(
    config: &Config,
    req: crate::api::PlanRequest,
) -> Result<
    impl FnOnce(&Engine, &std::sync::atomic::AtomicBool, Duration) -> Result<crate::api::PlanReply, ApiError>
    + Send
    + 'static,
    ApiError,
> {
    let deadline = Engine::check_timing(&req, config.deadline.as_secs_f64())?;
    Ok(move |engine: &Engine, _: &std::sync::atomic::AtomicBool, waited: Duration| {
        if waited.as_secs_f64() > deadline {
            return Err(ApiError {
                code: Code::Timeout,
                message: format!(
                    "waited {:.3} s for a planning thread, past the plan's deadline of {deadline} s: plan a newer state",
                    waited.as_secs_f64()
                ),
                field: Some("deadline".into()),
            });
        }
        let mut reply = engine.plan(&req)?;
        reply.computed_at = unix_now();
        reply.valid_until = reply.stamp.or(reply.computed_at).map(|t| t + req.planner.dt);
        reply.queued = Some(waited.as_secs_f64());
        Ok(reply)
    })
}

/// Seconds since the Unix epoch (UTC), as replies stamp them.
pub fn unix_now() -> Option<f64> {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).ok().map(|d| d.as_secs_f64())
}

/// The contract's answer of a full pool (503 with Retry-After on HTTP).
fn overloaded() -> ApiError {
    ApiError::new(Code::Overloaded, "every planning worker is busy: retry shortly")
}
