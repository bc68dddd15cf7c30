//! A bounded pool of planning threads. Planning is CPU-bound and must never run on the async reactor;
//! when every worker is busy and the queue is full, work is refused at once (the caller answers 503
//! with Retry-After) instead of queueing without bound. Each source (HTTP, zenoh) may hold at most a
//! share of the capacity, so a flood on one transport cannot starve the other.
//!
//! The service runs two pools, one per [`Lane`]: a control loop's plan never queues behind whole
//! flights, and the flights' threads run at a lower scheduling priority, so that on a machine whose
//! cores they fill a plan still gets a core when it needs one.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};

type Job = Box<dyn FnOnce() + Send>;

/// Who submits work; each has its own share of the pool.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    Http = 0,
    Zenoh = 1,
}

/// What kind of work a pool runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lane {
    /// One planning cycle (/v1/plan, the zenoh plan queryable and stream): milliseconds, and late
    /// is worthless.
    Plan = 0,
    /// Whole flights (/v1/simulate, /v1/fleet): seconds, and nobody's control loop waits on them.
    Flight = 1,
}

impl Lane {
    pub fn name(self) -> &'static str {
        match self {
            Lane::Plan => "plan",
            Lane::Flight => "flight",
        }
    }
}

/// Niceness of the flight lane's threads (Linux: per thread): the scheduler then gives a plan
/// thread about ten times their share of a core they contend for.
const FLIGHT_NICENESS: i32 = 10;

pub struct Pool {
    pub lane: Lane,
    queue: SyncSender<Job>,
    in_flight: [AtomicUsize; 2],
    rejected: [AtomicUsize; 2],
    /// Largest number of jobs (running + queued) one source may hold.
    share: usize,
    pub workers: usize,
    pub capacity: usize,
}

/// Refused: the pool (or this source's share of it) is full.
#[derive(Debug)]
pub struct Full;

/// A reserved place in the pool; dropped unused, it frees the place.
pub struct Slot {
    pool: Arc<Pool>,
    source: Source,
    held: bool,
}

impl Slot {
    pub fn lane(&self) -> Lane {
        self.pool.lane
    }

    /// Queue `work` in this place (see [`Pool::submit`]).
    pub fn submit<T: Send + 'static>(
        mut self,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<tokio::sync::oneshot::Receiver<Result<T, String>>, Full> {
        let s = self.source as usize;
        let (tx, rx) = tokio::sync::oneshot::channel();
        let pool = self.pool.clone();
        let job: Job = Box::new(move || {
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)).map_err(|p| {
                p.downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "panic".into())
            });
            pool.in_flight[s].fetch_sub(1, Ordering::SeqCst);
            let _ = tx.send(result);
        });
        match self.pool.queue.try_send(job) {
            Ok(()) => {
                // The job now owns the place and frees it when it ends.
                self.held = false;
                Ok(rx)
            }
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.pool.rejected[s].fetch_add(1, Ordering::Relaxed);
                Err(Full)
            }
        }
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        if self.held {
            self.pool.in_flight[self.source as usize].fetch_sub(1, Ordering::SeqCst);
        }
    }
}

/// Sets the flag when dropped: a request whose client went away (its future dropped) or whose
/// deadline passed tells its simulation to stop.
pub struct CancelOnDrop(pub Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl Pool {
    /// `workers` threads for `lane` and room for `queue` waiting jobs; a source may hold `share`
    /// (0..=1) of it all.
    pub fn new(lane: Lane, workers: usize, queue: usize, share: f64) -> Arc<Pool> {
        let (tx, rx) = sync_channel::<Job>(queue);
        let rx = Arc::new(Mutex::new(rx));
        for i in 0..workers {
            let rx = rx.clone();
            std::thread::Builder::new()
                .name(format!("hdwa-{}-{i}", lane.name()))
                .spawn(move || {
                    if lane == Lane::Flight {
                        lower_priority();
                    }
                    loop {
                        let job = match rx.lock().unwrap_or_else(|p| p.into_inner()).recv() {
                            Ok(job) => job,
                            Err(_) => return,
                        };
                        job();
                    }
                })
                .expect("spawn planning thread");
        }
        let capacity = workers + queue;
        Arc::new(Pool {
            lane,
            queue: tx,
            in_flight: Default::default(),
            rejected: Default::default(),
            share: ((capacity as f64 * share).ceil() as usize).max(1),
            workers,
            capacity,
        })
    }

    /// Hold a place in `source`'s share before doing any work for a request (parsing a large body,
    /// say), so that a full pool refuses at the cost of a counter, not of the request.
    pub fn reserve(self: &Arc<Self>, source: Source) -> Result<Slot, Full> {
        let s = source as usize;
        if self.in_flight[s].fetch_add(1, Ordering::SeqCst) >= self.share {
            self.in_flight[s].fetch_sub(1, Ordering::SeqCst);
            self.rejected[s].fetch_add(1, Ordering::Relaxed);
            return Err(Full);
        }
        Ok(Slot { pool: self.clone(), source, held: true })
    }

    /// Run `work` on a planning thread; its result arrives on the returned channel. A panic inside
    /// `work` is caught and reported as `Err` with the panic message, never taking the thread down.
    pub fn submit<T: Send + 'static>(
        self: &Arc<Self>,
        source: Source,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<tokio::sync::oneshot::Receiver<Result<T, String>>, Full> {
        self.reserve(source)?.submit(work)
    }

    pub fn in_flight(&self, source: Source) -> usize {
        self.in_flight[source as usize].load(Ordering::Relaxed)
    }

    pub fn rejected(&self, source: Source) -> usize {
        self.rejected[source as usize].load(Ordering::Relaxed)
    }
}

/// Lowers the calling thread's scheduling priority (on Linux the nice value is per thread). Best
/// effort: elsewhere, or refused, the thread runs at the process's priority.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority only reads its arguments; `who` 0 is the calling thread on Linux.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, FLIGHT_NICENESS);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_panicking_job_is_reported_and_the_pool_lives_on() {
        let pool = Pool::new(Lane::Plan, 1, 2, 1.0);
        let rx = pool.submit(Source::Http, || -> u32 { panic!("boom") }).unwrap();
        assert_eq!(rx.await.unwrap(), Err("boom".to_string()));
        let rx = pool.submit(Source::Http, || 7).unwrap();
        assert_eq!(rx.await.unwrap(), Ok(7));
        assert_eq!(pool.in_flight(Source::Http), 0);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_full_pool_refuses_at_once_and_each_source_keeps_its_share() {
        // One worker, one queue slot: capacity 2, each source may hold 1 (share 0.5).
        let pool = Pool::new(Lane::Flight, 1, 1, 0.5);
        let (release_tx, release_rx) = std::sync::mpsc::channel::<()>();
        let (started_tx, started_rx) = std::sync::mpsc::channel::<()>();
        let busy = pool
            .submit(Source::Zenoh, move || {
                started_tx.send(()).unwrap();
                release_rx.recv().ok()
            })
            .unwrap();
        // Wait until the worker holds it, so the queue slot is free again.
        started_rx.recv().unwrap();
        assert!(pool.submit(Source::Zenoh, || None::<()>).is_err(), "zenoh is over its share");
        let http = pool.submit(Source::Http, || 1).expect("http still has its share");
        assert!(pool.submit(Source::Http, || 2).is_err(), "the pool is full");
        assert_eq!(pool.rejected(Source::Zenoh), 1);
        release_tx.send(()).unwrap();
        assert_eq!(busy.await.unwrap(), Ok(Some(())));
        assert_eq!(http.await.unwrap(), Ok(1));
    }
}
