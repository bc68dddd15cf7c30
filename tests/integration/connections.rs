//! Slow and idle HTTP clients: a half-sent head or a trickled body is cut off at the read timeout,
//! and the connection cap holds further clients back until a place frees up.

use std::time::Duration;

use crate::common::{Server, plan_request};
use hybrid_dwa::api::Limits;
use hybrid_dwa::server::Config;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

fn addr(s: &Server) -> String {
    s.base.strip_prefix("http://").unwrap().to_string()
}

/// Everything the server sends until it closes the connection, or `None` if it is still open
/// after `wait`.
async fn until_closed(c: &mut TcpStream, wait: Duration) -> Option<String> {
    let mut got = Vec::new();
    match tokio::time::timeout(wait, c.read_to_end(&mut got)).await {
        Ok(_) => Some(String::from_utf8_lossy(&got).into_owned()),
        Err(_) => None,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_half_sent_head_is_cut_off_at_the_read_timeout() {
    let s = Server::start(Limits::default(), Config { read_timeout: Duration::from_millis(500), ..Config::default() })
        .await;
    let mut c = TcpStream::connect(addr(&s)).await.unwrap();
    c.write_all(b"POST /v1/plan HTTP/1.1\r\nHost: x\r\nContent-Type: appl").await.unwrap();
    // Well past the timeout but far short of forever (before, such a socket stayed open > 45 s).
    let end = until_closed(&mut c, Duration::from_secs(10)).await;
    assert!(end.is_some(), "the connection stayed open");
    // The same goes for a connection that never says anything.
    let mut idle = TcpStream::connect(addr(&s)).await.unwrap();
    assert!(until_closed(&mut idle, Duration::from_secs(10)).await.is_some(), "an idle connection stayed open");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_trickled_body_gets_408_and_gives_its_place_back() {
    let s = Server::start(
        Limits::default(),
        Config { workers: 1, queue: 0, read_timeout: Duration::from_millis(500), ..Config::default() },
    )
    .await;
    let body = serde_json::to_string(&plan_request("aligned")).unwrap();
    let mut c = TcpStream::connect(addr(&s)).await.unwrap();
    let head = format!(
        "POST /v1/plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    c.write_all(head.as_bytes()).await.unwrap();
    c.write_all(&body.as_bytes()[..10]).await.unwrap();
    let reply = until_closed(&mut c, Duration::from_secs(10)).await.expect("the connection stayed open");
    assert!(reply.starts_with("HTTP/1.1 408"), "{reply}");
    assert!(reply.contains("request_timeout"), "{reply}");
    // The one pool place it held is free again: a whole request is planned.
    let r = reqwest::Client::new().post(s.url("/v1/plan")).json(&plan_request("aligned")).send().await.unwrap();
    assert_eq!(r.status(), 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn past_the_connection_cap_a_client_waits_for_a_place() {
    let s = Server::start(
        Limits::default(),
        Config { max_connections: 2, read_timeout: Duration::from_secs(60), ..Config::default() },
    )
    .await;
    let mut idle: Vec<TcpStream> = Vec::new();
    for _ in 0..2 {
        idle.push(TcpStream::connect(addr(&s)).await.unwrap());
    }
    let url = s.url("/healthz");
    let waiting =
        tokio::spawn(async move { reqwest::Client::new().get(url).send().await.map(|r| r.status().as_u16()) });
    // Both places are held by clients that say nothing: the third is not served...
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert!(!waiting.is_finished(), "a third connection was served past a cap of 2");
    // ...until one of them leaves.
    drop(idle.pop());
    let status = tokio::time::timeout(Duration::from_secs(10), waiting)
        .await
        .expect("still waiting after a place freed")
        .unwrap()
        .unwrap();
    assert_eq!(status, 200);
}
