//! The integration tests that share one process: each module drives the service as one kind of
//! user would (over HTTP, over zenoh, from the command line). One binary, not one per file: every
//! test binary compiles the stack's generic code again and links it, 20 to 45 s of build per file.
//! `cargo test --test integration http::` runs one module.
//!
//! tests/faults.rs and tests/soak.rs stay binaries of their own: they start real processes and time
//! what they see (a lease's takeover, a latency's growth), so they must not share the machine with
//! these.

#[path = "../common/mod.rs"]
mod common;

mod cli;
mod connections;
mod fleet;
mod footprint;
mod garbage;
mod geography;
mod hardening;
mod http;
mod lanes;
mod moving;
mod openapi;
mod properties;
mod routes;
mod scenarios;
mod sensed;
mod stream_rules;
mod zenoh;
mod zenoh_fleet;
mod zenoh_secure;
