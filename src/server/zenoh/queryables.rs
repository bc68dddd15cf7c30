//! Request/reply over zenoh: `<prefix>/plan` and `<prefix>/simulate` (served by every instance), and
//! `<prefix>/instance/<id>/plan|simulate` (this instance only, so a client can pick one from the
//! liveliness tokens: zenoh does not balance queries between queryables on one key).
//!
//! The payload is the HTTP request body and the reply payload is byte for byte the HTTP reply body;
//! an error is a reply error whose payload is the contract's error body. Parsing, validation, caps and
//! the pool are HTTP's own (`parse`, `Engine`, `Service::run`), only the pool share differs.

use std::sync::Arc;
use std::time::Instant;

use tokio::task::JoinHandle;
use zenoh::Session;
use zenoh::bytes::Encoding;
use zenoh::key_expr::KeyExpr;
use zenoh::query::Query;

use crate::api::{ApiError, FleetRequest, PlanRequest, SimulateRequest, parse};
use crate::server::Service;
use crate::server::pool::{Lane, Source};

#[derive(Clone, Copy, Debug)]
enum Route {
    Plan,
    Simulate,
    Fleet,
}

impl Route {
    /// The metrics route: the HTTP route's name under `zenoh`.
    fn metric(self) -> &'static str {
        match self {
            Route::Plan => "zenoh/plan",
            Route::Simulate => "zenoh/simulate",
            Route::Fleet => "zenoh/fleet",
        }
    }
}

/// Declare the six queryables; each gets a task that hands every query to a task of its own, so a
/// long simulation never holds up a plan.
pub async fn declare(
    session: &Session,
    svc: &Arc<Service>,
    prefix: &str,
    instance: &str,
) -> zenoh::Result<Vec<JoinHandle<()>>> {
    let mut tasks = Vec::new();
    let keys = [
        (format!("{prefix}/plan"), Route::Plan),
        (format!("{prefix}/simulate"), Route::Simulate),
        (format!("{prefix}/fleet"), Route::Fleet),
        (format!("{prefix}/instance/{instance}/plan"), Route::Plan),
        (format!("{prefix}/instance/{instance}/simulate"), Route::Simulate),
        (format!("{prefix}/instance/{instance}/fleet"), Route::Fleet),
    ];
    for (key, route) in keys {
        let key: KeyExpr<'static> = KeyExpr::try_from(key)?;
        // `complete`: this queryable answers every key its expression matches (it is concrete), so
        // a default (BestMatching) query goes to one instance instead of to all of them.
        let queryable = session.declare_queryable(key.clone()).complete(true).await?;
        let svc = svc.clone();
        tasks.push(tokio::spawn(async move {
            while let Ok(query) = queryable.recv_async().await {
                tokio::spawn(answer(svc.clone(), route, key.clone(), query));
            }
        }));
    }
    Ok(tasks)
}

async fn answer(svc: Arc<Service>, route: Route, key: KeyExpr<'static>, query: Query) {
    let began = Instant::now();
    // The size is checked before the payload is copied out of zenoh's buffers (a fragmented
    // payload is gathered into one allocation by `to_bytes`).
    let too_large = query.payload().is_some_and(|p| p.len() > svc.config.max_body_bytes);
    let body =
        if too_large { Vec::new() } else { query.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default() };
    let result = if too_large {
        Err(ApiError::too_large("body", "the request body is over the size cap"))
    } else {
        match route {
            Route::Plan => plan(&svc, &body).await,
            Route::Simulate => simulate(&svc, &body).await,
            Route::Fleet => fleet(&svc, &body).await,
        }
    };
    let status = result.as_ref().map_or_else(|e| e.status(), |_| 200);
    svc.metrics.request(route.metric(), status);
    // Reply on our own (concrete) key: the query's may be a wildcard.
    let sent = match result {
        Ok(json) => query.reply(key.clone(), json).encoding(Encoding::APPLICATION_JSON).await,
        Err(e) => query.reply_err(e.to_json()).encoding(Encoding::APPLICATION_JSON).await,
    };
    if let Err(e) = sent {
        tracing::warn!(%key, "zenoh: cannot reply: {e}");
    }
    tracing::info!(%key, status, ms = began.elapsed().as_secs_f64() * 1e3, "query");
}

async fn plan(svc: &Arc<Service>, body: &[u8]) -> Result<String, ApiError> {
    let req: PlanRequest = parse(body)?;
    let job = crate::server::plan_job(&svc.config, req)?;
    // Serialised on the worker too: a reply can be large (`evaluation`, long trajectories).
    svc.run(Lane::Plan, Source::Zenoh, "zenoh/plan", move |engine, cancel, waited| {
        job(engine, cancel, waited).map(|r| to_json(&r))
    })
    .await
}

async fn simulate(svc: &Arc<Service>, body: &[u8]) -> Result<String, ApiError> {
    let req: SimulateRequest = parse(body)?;
    svc.run(Lane::Flight, Source::Zenoh, "zenoh/simulate", move |engine, cancel, _| {
        engine.simulate(&req, Some(cancel)).map(|r| to_json(&r))
    })
    .await
}

fn to_json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("reply serialises")
}

async fn fleet(svc: &Arc<Service>, body: &[u8]) -> Result<String, ApiError> {
    let req: FleetRequest = parse(body)?;
    svc.run(Lane::Flight, Source::Zenoh, "zenoh/fleet", move |engine, cancel, _| {
        engine.fleet(&req, Some(cancel)).map(|r| to_json(&r))
    })
    .await
}
