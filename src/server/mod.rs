//! `hdwa serve`: the HTTP service (axum) and, beside it, the zenoh transport; both thin adapters over
//! [`crate::api::Engine`] that share one bounded planning pool.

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
use pool::{CancelOnDrop, Pool, Source};

/// Service settings with safe defaults; every one is a flag of `hdwa serve`.
#[derive(Clone, Debug)]
pub struct Config {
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
            max_body_bytes: 4 << 20,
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
    pub pool: Arc<Pool>,
    pub metrics: Metrics,
    pub config: Config,
}

impl Service {
    pub fn new(engine: Engine, config: Config) -> Arc<Service> {
        let pool = Pool::new(config.workers, config.queue, config.source_share);
        Arc::new(Service { engine, pool, metrics: Metrics::default(), config })
    }

    /// Reserve a place on the pool for `source`, or the contract's `overloaded` error at once.
    pub fn admit(&self, source: Source) -> Result<pool::Slot, ApiError> {
        self.pool.reserve(source).map_err(|_| overloaded())
    }

    /// Run `work` on the pool with the deadline; the flag handed to `work` is set if the caller gives up.
    pub async fn run<T: Send + 'static>(
        self: &Arc<Self>,
        source: Source,
        route: &'static str,
        work: impl FnOnce(&Engine, &std::sync::atomic::AtomicBool) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let slot = self.admit(source)?;
        self.run_in(slot, route, work).await
    }

    /// [`run`](Self::run) in a place reserved beforehand with [`admit`](Self::admit).
    pub async fn run_in<T: Send + 'static>(
        self: &Arc<Self>,
        slot: pool::Slot,
        route: &'static str,
        work: impl FnOnce(&Engine, &std::sync::atomic::AtomicBool) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let cancel = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let _guard = CancelOnDrop(cancel.clone());
        let me = self.clone();
        let began = std::time::Instant::now();
        let rx = slot
            .submit(move || {
                // A job whose caller gave up while it queued (deadline, disconnect) never starts.
                if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                    return Err(ApiError::new(Code::Timeout, "the caller gave up before the job started"));
                }
                let r = work(&me.engine, &cancel);
                me.metrics.work(route, began.elapsed().as_secs_f64());
                r
            })
            .map_err(|_| overloaded())?;
        match tokio::time::timeout(self.config.deadline, rx).await {
            Ok(Ok(Ok(r))) => r,
            Ok(Ok(Err(panic))) => Err(ApiError::new(Code::Internal, format!("the planner failed on this request: {panic}"))),
            Ok(Err(_)) => Err(ApiError::new(Code::Internal, "the planning worker went away")),
            Err(_) => Err(ApiError::new(Code::Timeout, format!("the request took longer than the deadline of {:?}", self.config.deadline))),
        }
    }
}

/// The contract's answer of a full pool (503 with Retry-After on HTTP).
fn overloaded() -> ApiError {
    ApiError::new(Code::Overloaded, "every planning worker is busy: retry shortly")
}
