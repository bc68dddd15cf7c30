//! The simulated VTOL aircraft, in four ideas:
//! - `limits`: what the aircraft can do (paper Table 1 plus ours), as requests give it;
//! - `state`: where it is and how it moves (the body velocity, the pose a rollout carries);
//! - `response`: how it follows a command, one step of `dt` at a time: rate-limited lags, or
//!   (`lateral`, `coupled`) the paper's state-space lateral model closed by its control loops;
//! - `braking`: bounds on how long and how far it takes to stop, which the request caps and the
//!   braking check count on.
//!
//! Frames and units: world frame is local NED in the plane, `x` north and `y` east in metres;
//! `heading` is radians from north, positive clockwise. Body velocity is `[vx, vy, omega]`: forward
//! and starboard speed in m/s and turn rate (d heading/dt) in rad/s.
//!
//! The turn envelope (`envelope`) reads the limits and the response reads the envelope, so
//! the dependencies run one way: limits, then envelope, then response.

pub mod braking;
mod coupled;
pub mod envelope;
pub mod lateral;
pub mod limits;
pub mod response;
pub mod state;

pub use braking::{braking_distance_bound, braking_time_bound, turn_bound};
pub use limits::{G, RangeSensor, ResponseModel, Vehicle};
pub use response::Response;
pub use state::{Attitude, Command, Pose, State, Velocity, wrap_angle};
