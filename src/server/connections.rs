//! The HTTP accept loop: at most `max` connections open at once, a deadline on every request head,
//! graceful shutdown. axum's own `serve` sets no timer, so a client that sends half a header (or
//! opens a connection and says nothing) would hold its socket and task forever, and any number of
//! them could be open.
//!
//! - **Connection cap.** A connection holds a semaphore permit for its whole life; when all are
//!   taken the loop stops accepting, so further clients wait in the kernel's listen backlog instead
//!   of costing a task each.
//! - **Head timeout.** hyper's header-read timer starts whenever the connection waits for a request
//!   head, including the wait for the next request on an idle keep-alive connection, so the same
//!   limit also closes idle connections. The body's own deadline is enforced where the body is read
//!   (`http::admitted`), after a pool place is held.
//! - **Shutdown.** On the signal the loop stops accepting and every connection finishes its request
//!   in flight and closes; the loop returns once all permits are back.

use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::{Semaphore, watch};

/// Limits of the accept loop.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub max_connections: usize,
    /// Longest wait for a complete request head (also the idle keep-alive timeout).
    pub head_timeout: Duration,
}

/// Accept on `listener` and serve `app` until `shutdown` resolves; then drain.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: Limits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let max = limits.max_connections.clamp(1, Semaphore::MAX_PERMITS) as u32;
    let permits = Arc::new(Semaphore::new(max as usize));
    // Dropping the sender tells every connection to finish up.
    let (stop_tx, stop_rx) = watch::channel(());
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        let permit = tokio::select! {
            p = permits.clone().acquire_owned() => p.expect("the semaphore is never closed"),
            _ = &mut shutdown => break,
        };
        let (stream, peer) = tokio::select! {
            a = listener.accept() => match a {
                Ok(a) => a,
                Err(e) => {
                    // Out of file descriptors and the like: wait instead of spinning on the error.
                    tracing::warn!("http accept: {e}");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            _ = &mut shutdown => break,
        };
        let service = TowerToHyperService::new(app.clone());
        let mut stop = stop_rx.clone();
        tokio::spawn(async move {
            let _permit = permit;
            let mut builder = hyper::server::conn::http1::Builder::new();
            builder.timer(TokioTimer::new()).header_read_timeout(limits.head_timeout);
            let conn = builder.serve_connection(TokioIo::new(stream), service);
            let mut conn = std::pin::pin!(conn);
            tokio::select! {
                r = conn.as_mut() => log_end(peer, r),
                _ = stop.changed() => {
                    conn.as_mut().graceful_shutdown();
                    log_end(peer, conn.await);
                }
            }
        });
    }
    drop(stop_tx);
    drop(listener);
    // Every connection gives its permit back when it ends.
    let _all = permits.acquire_many(max).await.expect("the semaphore is never closed");
    Ok(())
}

fn log_end(peer: std::net::SocketAddr, r: Result<(), hyper::Error>) {
    if let Err(e) = r {
        tracing::debug!(%peer, "connection ended: {e}");
    }
}
