//! Shared by the integration tests: a real server on an ephemeral loopback port.

#![allow(dead_code)]

pub mod zenoh;

use std::sync::Arc;

use hybrid_dwa::api::{Engine, Limits};
use hybrid_dwa::server::{Config, Service, http};
use serde_json::Value;

pub struct Server {
    pub base: String,
    pub svc: Arc<Service>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    pub task: Option<tokio::task::JoinHandle<std::io::Result<()>>>,
}

impl Server {
    pub async fn start(limits: Limits, config: Config) -> Server {
        let svc = Service::new(Engine::new(limits), config);
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let base = format!("http://{}", listener.local_addr().unwrap());
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let task = tokio::spawn(http::serve_on(svc.clone(), listener, async {
            let _ = rx.await;
        }));
        Server { base, svc, stop: Some(tx), task: Some(task) }
    }

    pub async fn default() -> Server {
        Server::start(Limits::default(), Config::default()).await
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Begin a graceful shutdown; await `task` to see it finish.
    pub fn shutdown(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
    }
}

/// The real `hdwa` binary started with `args` (which should bind HTTP to port 0); returns it and
/// the base URL from its `listening on` line.
pub fn spawn_hdwa(args: &[&str]) -> (std::process::Child, String) {
    use std::io::{BufRead, BufReader};
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hdwa"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        // HDWA_TEST_LOG=1 shows the child's log (set RUST_LOG too) when a test needs a look inside.
        .stderr(if std::env::var_os("HDWA_TEST_LOG").is_some() {
            std::process::Stdio::inherit()
        } else {
            std::process::Stdio::null()
        })
        .spawn()
        .expect("start hdwa");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let base = line.trim().strip_prefix("listening on ").expect("the ready line").to_string();
    (child, base)
}

pub fn scenario(name: &str) -> Value {
    let s = hybrid_dwa::scenarios::by_name(name).expect("built-in scenario");
    serde_json::to_value(&s.request).unwrap()
}

/// A /v1/plan request at the start of a scenario.
pub fn plan_request(name: &str) -> Value {
    let mut v = scenario(name);
    let m = v.as_object_mut().unwrap();
    let start = m.remove("start").unwrap();
    m.remove("max_time");
    m.insert("state".into(), start);
    v
}

pub async fn post(client: &reqwest::Client, url: &str, body: &Value) -> (u16, reqwest::header::HeaderMap, Value) {
    let r = client.post(url).json(body).send().await.unwrap();
    let status = r.status().as_u16();
    let headers = r.headers().clone();
    let text = r.text().await.unwrap();
    let json = serde_json::from_str(&text).unwrap_or(Value::String(text));
    (status, headers, json)
}
