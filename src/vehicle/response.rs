//! How the aircraft follows a command. The response model is ours (docs/vehicle.md): each
//! channel follows its command through a first-order lag whose rate is clipped by that channel's
//! acceleration limit. Two couplings make it a VTOL: the turn rate is held inside the
//! coordinated-turn envelope (Eq. 13), and there is no lateral speed above the transition speed
//! (the autopilot stays in TRC, capping forward speed at `transition_speed`, until the lateral
//! speed has died out; above it the lateral command is zero). Asked for more than the transition
//! speed with no lateral speed, the autopilot leaves TRC: it drives the lateral speed out at the
//! lateral acceleration limit instead of through the lag.

use std::sync::Arc;

use super::lateral::StateSpace;
use super::limits::{ResponseModel, Vehicle};
use super::state::{Attitude, Command, Pose, State, Velocity};
use crate::envelope::{EnvelopeReading, TurnEnvelope};

/// Speeds closer than this to their command are snapped onto it, so that braking ends in a finite
/// number of steps (a pure lag only approaches zero).
pub(super) const SNAP_SPEED: f64 = 0.01;
pub(super) const SNAP_RATE: f64 = 0.0005;

/// The lateral speed snaps onto its command within this fraction of vy_max (0.1 m/s for the
/// paper's vehicle; never less than `SNAP_SPEED`). The aircraft stays in TRC until its lateral
/// speed is gone, and a pure lag with tau_y = 2 s takes 4.6 s to bring the last 0.1 m/s (a side
/// slip of 0.4 degrees at the transition speed) down to 0.01 m/s: one cycle's side-step command
/// held the paper's vehicle under 15 m/s that long. The state-space model leaves TRC at the same
/// lateral speed ([`Vehicle::trc_exit_speed`]).
pub const LATERAL_SNAP_FRACTION: f64 = 0.02;

/// The response model discretised at one step `dt`; built once per (vehicle, dt).
#[derive(Clone, Debug)]
pub struct Response {
    pub vehicle: Vehicle,
    pub dt: f64,
    pub envelope: EnvelopeReading,
    turn: TurnEnvelope,
    pub(super) alpha_x: f64,
    alpha_y: f64,
    alpha_omega: f64,
    /// The lateral channel's snap, m/s (`Vehicle::trc_exit_speed`).
    snap_y: f64,
    /// The discretised state-space model, when the vehicle flies it.
    pub state_space: Option<Arc<StateSpace>>,
}

impl Response {
    pub fn new(vehicle: &Vehicle, dt: f64, envelope: EnvelopeReading) -> Self {
        let alpha = |tau: f64| 1.0 - (-dt / tau).exp();
        Response {
            vehicle: vehicle.clone(),
            dt,
            envelope,
            turn: TurnEnvelope::new(vehicle, envelope),
            alpha_x: alpha(vehicle.tau_x),
            alpha_y: alpha(vehicle.tau_y),
            alpha_omega: alpha(vehicle.tau_omega),
            snap_y: vehicle.trc_exit_speed(),
            state_space: (vehicle.model == ResponseModel::StateSpace).then(|| Arc::new(StateSpace::new(vehicle, dt))),
        }
    }

    /// The lateral speed and the turn rate move together (the state-space model): the per-cycle
    /// tables of `fan`, which share them between candidates, do not apply.
    #[inline]
    pub fn coupled(&self) -> bool {
        self.state_space.is_some()
    }

    /// The pose a state from the wire starts at: for the state-space model at trim for its velocity
    /// (no roll rate, the bank that holds vy and omega steady), for the lags level.
    pub fn pose(&self, state: &State) -> Pose {
        let pose = Pose::new(*state);
        match &self.state_space {
            Some(ss) => {
                let v = &state.velocity;
                pose.with_attitude(Attitude { roll_rate: 0.0, bank: ss.trim_bank(v.vx, v.vy, v.omega) })
            }
            None => pose,
        }
    }

    /// Turn-rate limit at forward speed `vx`, rad/s.
    #[inline]
    pub fn turn_limit(&self, vx: f64) -> f64 {
        self.turn.limit(vx)
    }

    /// Advance one step of `dt` holding `command` (heading of `pose` within (-pi, pi]). Position moves
    /// along a straight segment with the velocity and heading at the end of the step (semi-implicit
    /// Euler). The planner's rollouts run the same four parts (in `rollout`, with the parts that do not
    /// depend on the whole command shared between candidates), so a prediction is bit for bit what the
    /// simulator then flies.
    pub fn step(&self, pose: &Pose, command: &Command) -> Pose {
        if let Some(ss) = &self.state_space {
            return self.coupled_step(ss, pose, command);
        }
        let s = &pose.state;
        let (vx, vy) = self.translation_step(s.velocity.vx, s.velocity.vy, command.vx, command.vy);
        let omega = self.turn_step(s.velocity.omega, command.omega, vx);
        let (cos, sin) = pose.cos_sin();
        let (cos, sin, heading) = self.heading_step(cos, sin, s.heading, omega);
        let (x, y) = self.advance(s.x, s.y, cos, sin, vx, vy);
        Pose::with_cos_sin(State { x, y, heading, velocity: Velocity { vx, vy, omega } }, cos, sin)
    }

    /// Forward and lateral speed after one step toward `(vx_cmd, vy_cmd)`, with the TRC coupling.
    #[inline]
    pub fn translation_step(&self, vx: f64, vy: f64, vx_cmd: f64, vy_cmd: f64) -> (f64, f64) {
        let (vx0, vy0) = (vx, vy);
        let v = &self.vehicle;
        let vc = v.transition_speed;
        let mut vx_cmd = vx_cmd.clamp(v.vx_min, v.vx_max);
        let leaving = vy_cmd == 0.0 && vx_cmd > vc;
        if vy != 0.0 {
            vx_cmd = vx_cmd.min(vc);
        }
        let vx = lag(vx, vx_cmd, self.alpha_x, v.ax_max * self.dt, SNAP_SPEED);
        let vy_cmd = if vx > vc { 0.0 } else { vy_cmd.clamp(-v.vy_max, v.vy_max) };
        // Leaving TRC for forward flight, the lateral speed is nulled at the acceleration limit:
        // through the lag (tau_y = 2 s) 1.6 m/s took 5.5 s to die out, longer than the horizon,
        // so every forward command from there flew the same rollout at v_c, and a hybrid that had
        // side-stepped once stayed in TRC for the rest of the flight (wall family, seed 72 map 1:
        // 18.4 s at 15 m/s against the non-holonomic planner's 15.6 s at up to 25 m/s).
        let alpha_y = if leaving { 1.0 } else { self.alpha_y };
        let vy = lag(vy, vy_cmd, alpha_y, v.ay_max * self.dt, self.snap_y);
        match v.speed_max {
            Some(top) => within_norm(vx0, vy0, vx, vy, top),
            None => (vx, vy),
        }
    }

    /// Turn rate after one step toward `omega_cmd`, held inside the envelope at the new speed `vx`.
    #[inline]
    pub fn turn_step(&self, omega: f64, omega_cmd: f64, vx: f64) -> f64 {
        let limit = self.turn_limit(vx);
        let omega_cmd = omega_cmd.clamp(-limit, limit);
        lag(omega, omega_cmd, self.alpha_omega, self.vehicle.omega_dot_max * self.dt, SNAP_RATE).clamp(-limit, limit)
    }

    /// Heading (and its cosine and sine) after turning at `omega` for one step.
    #[inline]
    pub fn heading_step(&self, cos: f64, sin: f64, heading: f64, omega: f64) -> (f64, f64, f64) {
        let delta = omega * self.dt;
        let (sd, cd) = small_angle_sin_cos(delta);
        // |delta| < pi, so one correction wraps it (no fmod in the hot loop).
        let mut heading = heading + delta;
        if heading > std::f64::consts::PI {
            heading -= std::f64::consts::TAU;
        } else if heading <= -std::f64::consts::PI {
            heading += std::f64::consts::TAU;
        }
        (cos * cd - sin * sd, sin * cd + cos * sd, heading)
    }

    /// Time (s) an aircraft that wants to speed up past the transition speed takes to leave TRC
    /// from lateral speed `vy`: the lateral speed driven out at the acceleration limit down to the
    /// snap (0.4 s from 1.5 m/s for the paper's vehicle). Until then the forward speed stays at or
    /// below the transition speed.
    pub fn lateral_settling_time(&self, vy: f64) -> f64 {
        let vy = vy.abs();
        if vy == 0.0 {
            return 0.0;
        }
        let max_delta = self.vehicle.ay_max * self.dt;
        ((vy - self.snap_y) / max_delta).ceil().max(1.0) * self.dt
    }

    /// Position after one step at body speed `(vx, vy)` with the heading's `cos` and `sin`.
    #[inline]
    pub fn advance(&self, x: f64, y: f64, cos: f64, sin: f64, vx: f64, vy: f64) -> (f64, f64) {
        (x + (vx * cos - vy * sin) * self.dt, y + (vx * sin + vy * cos) * self.dt)
    }
}

/// `(vx, vy)`, flown after `(vx0, vy0)`, scaled back along its direction to the norm limit `top`:
/// the channels' lags move separately, so between two commands inside the norm (from sideways to
/// forward, say) their sum can pass it. An aircraft already faster than `top` (a state given so)
/// may not speed up, but is not stopped short either: its lags bring it inside.
fn within_norm(vx0: f64, vy0: f64, vx: f64, vy: f64, top: f64) -> (f64, f64) {
    let (speed, limit) = (vx.hypot(vy), top.max(vx0.hypot(vy0)));
    if speed <= limit {
        return (vx, vy);
    }
    // The scaled speed may round a unit above the limit (a reply read 12.000000000000002 at 12).
    let mut k = limit / speed;
    while (vx * k).hypot(vy * k) > limit {
        k = k.next_down();
    }
    (vx * k, vy * k)
}

/// One step of a rate-limited first-order lag from `v` toward `target`.
pub(super) fn lag(v: f64, target: f64, alpha: f64, max_delta: f64, snap: f64) -> f64 {
    let next = v + ((target - v) * alpha).clamp(-max_delta, max_delta);
    if (target - next).abs() <= snap { target } else { next }
}

/// sin and cos of a small angle by Taylor series; exact to ~1e-12 for |a| <= 0.1 rad, and falls back
/// to the library call beyond that.
fn small_angle_sin_cos(a: f64) -> (f64, f64) {
    if a.abs() > 0.1 {
        return a.sin_cos();
    }
    const S3: f64 = 1.0 / 6.0;
    const S5: f64 = 1.0 / 20.0;
    const S7: f64 = 1.0 / 42.0;
    const C2: f64 = 0.5;
    const C4: f64 = 1.0 / 12.0;
    const C6: f64 = 1.0 / 30.0;
    let a2 = a * a;
    let sin = a * (1.0 - a2 * S3 * (1.0 - a2 * S5 * (1.0 - a2 * S7)));
    let cos = 1.0 - a2 * C2 * (1.0 - a2 * C4 * (1.0 - a2 * C6));
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hover() -> Pose {
        Pose::new(State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::ZERO })
    }

    #[test]
    fn forward_lag_is_rate_limited_then_first_order() {
        let r = Response::new(&Vehicle::default(), 0.2, EnvelopeReading::Coordinated);
        // From hover toward 30 m/s: (30-0)*(1-e^-0.2)=5.44 > 4*0.2, so the rate limit 0.8 m/s applies.
        let p = r.step(&hover(), &Velocity::new(30.0, 0.0, 0.0));
        assert!((p.state.velocity.vx - 0.8).abs() < 1e-12);
        // Close to the command the lag governs: from 29 toward 30 the step is (1)(1-e^-0.2)=0.1813.
        let mut s = p.state;
        s.velocity.vx = 29.0;
        let p = r.step(&Pose::new(s), &Velocity::new(30.0, 0.0, 0.0));
        assert!((p.state.velocity.vx - (29.0 + (1.0 - (-0.2f64).exp()))).abs() < 1e-12);
    }

    #[test]
    fn moves_north_at_heading_zero_and_east_at_ninety_degrees() {
        let r = Response::new(&Vehicle::default(), 0.2, EnvelopeReading::Coordinated);
        let p = r.step(&hover(), &Velocity::new(10.0, 0.0, 0.0));
        assert!(p.state.x > 0.0 && p.state.y.abs() < 1e-12);
        let s = State { x: 0.0, y: 0.0, heading: std::f64::consts::FRAC_PI_2, velocity: Velocity::ZERO };
        let p = r.step(&Pose::new(s), &Velocity::new(10.0, 0.0, 0.0));
        assert!(p.state.y > 0.0 && p.state.x.abs() < 1e-9);
        // Starboard side-step at heading 0 goes east.
        let p = r.step(&hover(), &Velocity::new(0.0, 5.0, 0.0));
        assert!(p.state.y > 0.0 && p.state.x.abs() < 1e-12);
    }

    #[test]
    fn no_lateral_speed_above_transition_speed() {
        let r = Response::new(&Vehicle::default(), 0.2, EnvelopeReading::Coordinated);
        let mut p = Pose::new(State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::new(14.0, 3.0, 0.0) });
        for _ in 0..200 {
            p = r.step(&p, &Velocity::new(30.0, 3.0, 0.0));
            let v = p.state.velocity;
            assert!(v.vx <= 15.0 || v.vy == 0.0, "vx {} with vy {}", v.vx, v.vy);
        }
        // Holding a lateral command keeps the aircraft in TRC at the transition speed.
        assert!((p.state.velocity.vx - 15.0).abs() < 1e-9);
        // Dropping the lateral command lets it accelerate once vy has died out.
        for _ in 0..200 {
            p = r.step(&p, &Velocity::new(30.0, 0.0, 0.0));
        }
        assert_eq!(p.state.velocity.vy, 0.0);
        assert!(p.state.velocity.vx > 29.9);
    }

    #[test]
    fn lateral_settling_time_matches_stepping() {
        let r = Response::new(&Vehicle::default(), 0.2, EnvelopeReading::Coordinated);
        for vy in [0.005, 0.3, 1.5, 5.0] {
            let mut p = Pose::new(State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::new(10.0, vy, 0.0) });
            let mut t = 0.0;
            while p.state.velocity.vy != 0.0 {
                p = r.step(&p, &Velocity::new(30.0, 0.0, 0.0));
                t += 0.2;
            }
            let estimate = r.lateral_settling_time(vy);
            assert!((estimate - t).abs() <= 0.2 + 1e-9, "vy {vy}: stepped {t} s, estimated {estimate} s");
        }
    }

    #[test]
    fn a_norm_limit_holds_between_commands_inside_it() {
        // Sideways at the limit, then forward at it: the forward channel (10 m/s^2) fills in faster
        // than the lateral one (1 m/s^2) dies out, so per axis the aircraft flies the diagonal faster.
        let fast_x = Vehicle {
            vx_min: -12.0,
            vy_max: 12.0,
            ax_max: 10.0,
            ay_max: 1.0,
            tau_x: 0.3,
            tau_y: 2.0,
            ..Vehicle::default()
        };
        let start = Pose::new(State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::new(0.0, 12.0, 0.0) });
        let top = |vehicle: &Vehicle| {
            let r = Response::new(vehicle, 0.1, EnvelopeReading::Coordinated);
            let mut p = start;
            let mut top: f64 = 0.0;
            for _ in 0..100 {
                p = r.step(&p, &Velocity::new(12.0, 0.0, 0.0));
                top = top.max(p.state.velocity.vx.hypot(p.state.velocity.vy));
            }
            (top, p.state.velocity)
        };
        let (per_axis, _) = top(&fast_x);
        assert!(per_axis > 14.0, "per axis the diagonal reaches {per_axis} m/s");
        let (normed, end) = top(&Vehicle { speed_max: Some(12.0), ..fast_x.clone() });
        assert!(normed <= 12.0, "with the norm {normed} m/s");
        assert_eq!((end.vx, end.vy), (12.0, 0.0), "and it still settles on the command");
        // Given faster than the norm, it is not stopped short: it slows through its lags.
        let r = Response::new(&Vehicle { speed_max: Some(12.0), ..fast_x }, 0.1, EnvelopeReading::Coordinated);
        let p = r.step(
            &Pose::new(State { velocity: Velocity::new(14.0, 0.0, 0.0), ..start.state }),
            &Velocity::new(12.0, 0.0, 0.0),
        );
        assert!(p.state.velocity.vx > 13.0 && p.state.velocity.vx < 14.0, "{}", p.state.velocity.vx);
    }
}
