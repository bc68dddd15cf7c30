//! hybrid-dwa: the hybrid dynamic window approach of *A Hybrid Dynamic Window Approach for Collision
//! Avoidance of VTOL UAVs* (our reading of it: docs/planner.md). Every front end — the `hdwa`
//! command line, the HTTP service, zenoh, the web page — is a thin adapter over [`api`], which speaks
//! the JSON of `api/openapi.yaml`.
//!
//! Without the default `server` feature the crate is the planner core alone (no tokio, axum or
//! zenoh): `hybrid-dwa = { version = "0.1", default-features = false }`.
//!
//! Frames and units everywhere: x north, y east (m); heading from north, clockwise (rad); body
//! velocity `[vx, vy, omega]` (m/s, m/s, rad/s).

pub mod critics;
pub mod envelope;
pub mod fan;
pub mod fixed_point;
pub mod fleet;
pub mod objective;
pub mod planner;
pub mod rollout;
pub mod scaling;
pub mod search;
pub mod side_step;
pub mod responses;
pub mod sim;
pub mod vehicle;
pub mod window;
pub mod world;
pub mod api;
pub mod scenarios;
pub mod svg;
#[cfg(feature = "server")]
pub mod server;
pub mod suite;
