//! The HTTP adapter (axum 0.8): routes of `api/openapi.yaml` (served itself at /openapi.yaml), the
//! embedded web page, bearer token, CORS, body cap, one log line per request, graceful shutdown.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant;

use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};

use super::Service;
use super::pool::{Lane, Source};
use crate::api::{ApiError, Code, FleetRequest, PlanRequest, SimulateRequest, parse};

mod web {
    include!(concat!(env!("OUT_DIR"), "/web_files.rs"));
}

fn json(status: StatusCode, body: String) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], body).into_response().with_status(status)
}

trait WithStatus {
    fn with_status(self, s: StatusCode) -> Self;
}
impl WithStatus for Response {
    fn with_status(mut self, s: StatusCode) -> Self {
        *self.status_mut() = s;
        self
    }
}

/// The contract's error body with its status; 503 carries Retry-After.
pub fn error_response(e: &ApiError) -> Response {
    let status = StatusCode::from_u16(e.status()).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let mut r = json(status, e.to_json());
    if status == StatusCode::SERVICE_UNAVAILABLE {
        r.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    }
    r
}

fn reply<T: serde::Serialize>(r: Result<T, ApiError>) -> Response {
    match r {
        Ok(v) => json(StatusCode::OK, serde_json::to_string(&v).expect("reply serialises")),
        Err(e) => error_response(&e),
    }
}

/// The body, read only once a pool place is held (a client that sends slowly holds no worker, and
/// one that is refused sends nothing more), or the contract's 413 past the cap.
async fn read_body(body: Body, cap: usize) -> Result<Bytes, ApiError> {
    axum::body::to_bytes(body, cap).await.map_err(|e| {
        let too_large = std::error::Error::source(&e).is_some_and(|s| s.is::<http_body_util::LengthLimitError>());
        if too_large {
            ApiError::too_large("body", format!("the request body is over the size cap of {cap} bytes"))
        } else {
            ApiError::new(Code::InvalidRequest, format!("cannot read the body: {e}"))
        }
    })
}

/// Only JSON bodies are planned. A page in the operator's browser may send a cross-site "simple"
/// request (text/plain, no preflight) to a service on loopback; refusing it before any work keeps
/// such a page from making the service plan.
fn json_body(headers: &axum::http::HeaderMap) -> Result<(), ApiError> {
    let given = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("");
    let essence = given.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    if essence == "application/json" || (essence.starts_with("application/") && essence.ends_with("+json")) {
        Ok(())
    } else {
        let shown = if given.is_empty() { "none".to_string() } else { format!("{given:?}") };
        Err(ApiError {
            code: Code::UnsupportedMediaType,
            message: format!("send the body as JSON with Content-Type: application/json (got {shown})"),
            field: None,
        })
    }
}

/// What every planning route does before the work: a JSON body, a pool place, then the body read
/// and parsed (in that order, so that a refusal costs nothing).
async fn admitted<T: serde::de::DeserializeOwned>(
    svc: &Service,
    lane: Lane,
    req: Request,
) -> Result<(super::pool::Slot, T), ApiError> {
    json_body(req.headers())?;
    let slot = svc.admit(lane, Source::Http)?;
    // The place is held while the body arrives: a client trickling it in gives the place back.
    let t = svc.config.read_timeout;
    let body =
        tokio::time::timeout(t, read_body(req.into_body(), svc.config.max_body_bytes)).await.map_err(|_| {
            ApiError::new(Code::RequestTimeout, format!("the body did not arrive within {t:?}: send it whole, at once"))
        })??;
    Ok((slot, parse(&body)?))
}

async fn plan(State(svc): State<Arc<Service>>, req: Request) -> Response {
    let r = async {
        let (slot, req): (_, PlanRequest) = admitted(&svc, Lane::Plan, req).await?;
        let job = super::plan_job(&svc.config, req)?;
        svc.run_in(slot, "/v1/plan", job).await
    };
    reply(r.await)
}

async fn simulate(State(svc): State<Arc<Service>>, req: Request) -> Response {
    let r = async {
        let (slot, req): (_, SimulateRequest) = admitted(&svc, Lane::Flight, req).await?;
        svc.run_in(slot, "/v1/simulate", move |engine, cancel, _| engine.simulate(&req, Some(cancel))).await
    };
    reply(r.await)
}

async fn fleet(State(svc): State<Arc<Service>>, req: Request) -> Response {
    let r = async {
        let (slot, req): (_, FleetRequest) = admitted(&svc, Lane::Flight, req).await?;
        svc.run_in(slot, "/v1/fleet", move |engine, cancel, _| engine.fleet(&req, Some(cancel))).await
    };
    reply(r.await)
}

async fn scenarios() -> Response {
    reply::<_>(Ok(crate::scenarios::builtin()))
}

async fn objectives() -> Response {
    reply::<_>(Ok(crate::api::objectives()))
}

/// The wire contract itself (api/openapi.yaml, embedded at build time), at GET /openapi.yaml.
const OPENAPI: &str = include_str!("../../api/openapi.yaml");

async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/yaml")], OPENAPI).into_response()
}

async fn healthz() -> Response {
    json(StatusCode::OK, r#"{"status":"ok"}"#.into())
}

async fn metrics(State(svc): State<Arc<Service>>) -> Response {
    let text = svc.metrics.render([&svc.plans, &svc.flights], svc.engine.cache_stats());
    ([(header::CONTENT_TYPE, "text/plain; version=0.0.4")], text).into_response()
}

fn content_type(path: &str) -> &'static str {
    match path.rsplit('.').next() {
        Some("html") => "text/html; charset=utf-8",
        Some("js") | Some("mjs") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("json") => "application/json",
        Some("png") => "image/png",
        Some("svg") => "image/svg+xml",
        _ => "application/octet-stream",
    }
}

async fn static_file(req: Request) -> Response {
    let path = req.uri().path().trim_start_matches('/');
    let path = if path.is_empty() { "index.html" } else { path };
    match web::FILES.iter().find(|(p, _)| *p == path) {
        Some((p, bytes)) => ([(header::CONTENT_TYPE, content_type(p))], Body::from(*bytes)).into_response(),
        None => error_response(&ApiError {
            code: Code::NotFound,
            message: format!("no such route or file: /{path}"),
            field: None,
        })
        .with_status(StatusCode::NOT_FOUND),
    }
}

/// One log line and one metrics count per request.
async fn observe(State(svc): State<Arc<Service>>, req: Request, next: Next) -> Response {
    let began = Instant::now();
    let method = req.method().clone();
    let path = req.uri().path().to_string();
    let route = match path.as_str() {
        "/v1/plan" | "/v1/simulate" | "/v1/fleet" | "/v1/scenarios" | "/v1/objectives" | "/healthz" | "/metrics"
        | "/openapi.yaml" => path.clone(),
        p if p.starts_with("/v1/") => "/v1/other".into(),
        _ => "static".into(),
    };
    let res = next.run(req).await;
    let status = res.status().as_u16();
    svc.metrics.request(&route, status);
    tracing::info!(%method, path, status, ms = began.elapsed().as_secs_f64() * 1e3, "request");
    res
}

/// `/v1/*` (and `/metrics` with `--metrics-need-token`) needs `Authorization: Bearer <token>`
/// when a token is set.
async fn authorize(State(svc): State<Arc<Service>>, req: Request, next: Next) -> Response {
    if let Some(token) = &svc.config.token {
        let given = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        if !given.is_some_and(|g| same_secret(g.as_bytes(), token.as_bytes())) {
            let e = ApiError {
                code: Code::Unauthorized,
                message: "send Authorization: Bearer <token> (hdwa serve --token)".into(),
                field: None,
            };
            let mut r = error_response(&e).with_status(StatusCode::UNAUTHORIZED);
            r.headers_mut().insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
            return r;
        }
    }
    next.run(req).await
}

/// Equal, in time that depends on the lengths only (not on where the first difference is), so that
/// timing the refusals does not spell out the token a byte at a time.
fn same_secret(given: &[u8], token: &[u8]) -> bool {
    given.len() == token.len() && given.iter().zip(token).fold(0u8, |acc, (a, b)| acc | (a ^ b)) == 0
}

async fn method_not_allowed() -> Response {
    error_response(&ApiError { code: Code::MethodNotAllowed, message: "use POST with a JSON body".into(), field: None })
        .with_status(StatusCode::METHOD_NOT_ALLOWED)
}

pub fn router(svc: Arc<Service>) -> Router {
    let api = Router::new()
        .route("/v1/plan", post(plan).fallback(method_not_allowed))
        .route("/v1/simulate", post(simulate).fallback(method_not_allowed))
        .route("/v1/fleet", post(fleet).fallback(method_not_allowed))
        .route("/v1/scenarios", get(scenarios))
        .route("/v1/objectives", get(objectives))
        .route_layer(middleware::from_fn_with_state(svc.clone(), authorize));
    let mut metrics_route = Router::new().route("/metrics", get(metrics));
    if svc.config.metrics_need_token {
        metrics_route = metrics_route.route_layer(middleware::from_fn_with_state(svc.clone(), authorize));
    }
    let mut app = Router::new()
        .merge(api)
        .merge(metrics_route)
        .route("/healthz", get(healthz))
        .route("/openapi.yaml", get(openapi))
        .fallback(static_file)
        .layer(tower_http::catch_panic::CatchPanicLayer::custom(|_| {
            error_response(&ApiError::new(Code::Internal, "the service failed on this request"))
        }));
    if let Some(origin) = &svc.config.cors_origin {
        let cors = tower_http::cors::CorsLayer::new()
            .allow_methods([axum::http::Method::GET, axum::http::Method::POST])
            .allow_headers([header::CONTENT_TYPE, header::AUTHORIZATION]);
        let cors = if origin == "*" {
            cors.allow_origin(tower_http::cors::Any)
        } else {
            cors.allow_origin(origin.parse::<HeaderValue>().expect("validated origin"))
        };
        app = app.layer(cors);
    }
    app.layer(middleware::from_fn_with_state(svc.clone(), observe)).with_state(svc)
}

/// Serve until `shutdown` resolves, then finish what is in flight. Prints `listening on http://ADDR`
/// on standard output once the socket is bound.
pub async fn serve(
    svc: Arc<Service>,
    addr: SocketAddr,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let listener = tokio::net::TcpListener::bind(addr).await?;
    let local = listener.local_addr()?;
    println!("listening on http://{local}");
    tracing::info!(%local, "http listening");
    serve_on(svc, listener, shutdown).await
}

/// Serve on a bound listener (tests bind 127.0.0.1:0 themselves) until `shutdown` resolves.
pub async fn serve_on(
    svc: Arc<Service>,
    listener: tokio::net::TcpListener,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let limits = super::connections::Limits {
        max_connections: svc.config.max_connections,
        head_timeout: svc.config.read_timeout,
    };
    super::connections::serve(listener, router(svc), limits, shutdown).await
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutting down: finishing requests in flight");
}
