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

// The pipeline, bottom up: the map, the aircraft, the planner, flights, the wire, the service.
pub mod api;
pub mod fleet;
pub mod geo;
#[cfg(feature = "server")]
pub mod mavlink;
pub mod planner;
#[cfg(feature = "server")]
pub mod server;
pub mod sim;
pub mod vehicle;
pub mod world;

// Around it: the generated map suite, the built-in scenarios, pictures of flights and of responses.
pub mod responses;
pub mod scenarios;
pub mod suite;
pub mod svg;

// The planner's and the aircraft's parts that the wire types and the front ends name, at the top
// as before: `window::Mode`, `rollout::Goal`, `objective::ObjectiveKind`, `envelope`, ...
pub use planner::{critics, fan, fixed_point, objective, rollout, scaling, search, side_step, window};
pub use vehicle::envelope;
