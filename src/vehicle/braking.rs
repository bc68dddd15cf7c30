//! How long and how far the aircraft takes to stop with the stop command: upper bounds that the
//! request caps count before any work starts and the braking check relies on.

use super::limits::{G, ResponseModel, Vehicle};
use super::response::{SNAP_RATE, SNAP_SPEED};
use super::state::Velocity;

/// The state-space model's lateral channel brakes like a lag of tau_y behind the roll loop:
/// this much more time constant (s) covers the roll loop's lag and the overshoot of the third-order
/// loop, and a bank already held at the start (up to the bank limit) flies on for about this
/// long (s) before the roll loop has it back. Checked over a grid of starts, not proven
/// (`state_space_braking_stays_within_its_bounds`).
const COUPLED_EXTRA_LAG: f64 = 1.0;
const COUPLED_ATTITUDE_TIME: f64 = 1.0;

/// (time constant s, deceleration m/s^2) of the lateral channel's braking for `vehicle`'s model,
/// and the distance (m) a held bank adds to it.
fn lateral_channel(vehicle: &Vehicle) -> (f64, f64, f64) {
    match vehicle.model {
        ResponseModel::Lags => (vehicle.tau_y, vehicle.ay_max, 0.0),
        ResponseModel::StateSpace => {
            let bank = vehicle.bank_max.min((vehicle.ay_max / G).atan());
            let a = G * bank.tan();
            (vehicle.tau_y + COUPLED_EXTRA_LAG, a, 0.5 * a * COUPLED_ATTITUDE_TIME * COUPLED_ATTITUDE_TIME)
        }
    }
}

/// An upper bound (s) on the time the response model needs to bring `vehicle` from any speed it
/// can fly to rest: per channel, the rate-limited part (top speed over acceleration) plus the lag
/// part (tau times the e-foldings from top speed down to the snap speed), plus one period. The
/// braking check never steps longer than this (nor longer than its own 60 s cap), so the request
/// caps count it before any work starts.
pub fn braking_time_bound(vehicle: &Vehicle, dt: f64) -> f64 {
    let channel = |v: f64, a: f64, tau: f64| v / a + tau * (v.max(SNAP_SPEED) / SNAP_SPEED).ln();
    let (tau_y, ay, _) = lateral_channel(vehicle);
    // The state-space model's lateral channel may start banked (the attitude time) and has to wait
    // for the forward speed to snap before it can snap (nothing lateral is asked for until then).
    let lateral = match vehicle.model {
        ResponseModel::Lags => channel(vehicle.vy_max, ay, tau_y),
        ResponseModel::StateSpace => {
            channel(vehicle.vx_max.max(-vehicle.vx_min), vehicle.ax_max, vehicle.tau_x)
                + COUPLED_ATTITUDE_TIME
                + channel(vehicle.vy_max.max(1.0), ay, tau_y)
        }
    };
    // A vehicle with an outline must stop turning as well (the braking check waits for it).
    let turn = if vehicle.footprint.is_some() {
        vehicle.omega_max / vehicle.omega_dot_max
            + vehicle.tau_omega * (vehicle.omega_max.max(SNAP_RATE) / SNAP_RATE).ln()
    } else {
        0.0
    };
    channel(vehicle.vx_max.max(-vehicle.vx_min), vehicle.ax_max, vehicle.tau_x).max(lateral).max(turn) + dt
}

/// Upper bound on the angle (rad) turned while the turn rate `omega` is brought to rest by the
/// lags' yaw channel (lag then rate limit, plus a step, as [`braking_distance_bound`] per channel).
/// Infinite for the state-space model, whose yaw is tied to its bank: the braking check then steps
/// the turn to rest instead of bounding it.
pub fn turn_bound(vehicle: &Vehicle, omega: f64, dt: f64) -> f64 {
    match vehicle.model {
        ResponseModel::Lags => {
            let w = omega.abs();
            w * vehicle.tau_omega + w * w / (2.0 * vehicle.omega_dot_max) + w * dt
        }
        ResponseModel::StateSpace => f64::INFINITY,
    }
}

/// Upper bound on the distance (m) flown while braking from body speed `velocity` to rest with the
/// stop command: per channel, v*tau + v^2/(2a) (lag then rate limit) plus one step of discretisation.
pub fn braking_distance_bound(vehicle: &Vehicle, velocity: &Velocity, dt: f64) -> f64 {
    let channel = |v: f64, tau: f64, a: f64| {
        let v = v.abs();
        v * tau + v * v / (2.0 * a) + v * dt
    };
    let (tau_y, ay, attitude) = lateral_channel(vehicle);
    channel(velocity.vx, vehicle.tau_x, vehicle.ax_max) + channel(velocity.vy, tau_y, ay) + attitude
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::EnvelopeReading;
    use crate::vehicle::{Pose, Response, State};

    #[test]
    fn braking_reaches_exact_rest_within_the_bound() {
        let v = Vehicle::default();
        let r = Response::new(&v, 0.2, EnvelopeReading::Coordinated);
        let start = State { x: 0.0, y: 0.0, heading: 0.3, velocity: Velocity::new(30.0, 0.0, 0.1) };
        let bound = braking_distance_bound(&v, &start.velocity, 0.2);
        let mut p = Pose::new(start);
        let mut path = 0.0;
        let mut steps = 0;
        while p.state.velocity != Velocity::ZERO {
            let q = r.step(&p, &Velocity::ZERO);
            path += (q.state.x - p.state.x).hypot(q.state.y - p.state.y);
            p = q;
            steps += 1;
            assert!(steps < 1000);
        }
        assert!(path <= bound, "path {path} bound {bound}");
        // 30 m/s at 4 m/s^2 is 112.5 m of continuous deceleration; stepping with the end-of-step speed
        // flies one step's worth (30 * 0.2 / 2 = 3 m) less, and the lag's tail adds a little back.
        assert!(path > 112.5 - 3.0, "path {path}");
    }

    /// The state-space model from a grid of starts (speeds, turn rates, banks and roll rates the
    /// model flies, the three fallbacks): it comes to exact rest, bank and roll rate included, within
    /// the distance bound from the start's velocity and the time bound. Empirical, not a proof.
    #[test]
    fn state_space_braking_stays_within_its_bounds() {
        use crate::vehicle::{Attitude, ResponseModel};
        let v = Vehicle { model: ResponseModel::StateSpace, ..Vehicle::default() };
        let dt = 0.2;
        let r = Response::new(&v, dt, EnvelopeReading::Coordinated);
        let time_bound = braking_time_bound(&v, dt);
        let (mut worst_ratio, mut worst_time) = (0.0f64, 0.0f64);
        for vx in [0.0, 3.0, 10.0, 15.0, 20.0, 30.0] {
            for vy in [-5.0, -1.0, 0.0, 2.0, 5.0] {
                let vy = if vx > v.transition_speed { vy * 0.02 } else { vy };
                for omega in [-0.3f64, 0.0, 0.1] {
                    let omega = omega.clamp(-r.turn_limit(vx), r.turn_limit(vx));
                    for (bank, roll_rate) in [(0.0, 0.0), (0.34, 0.0), (-0.34, 0.5), (0.2, -0.5)] {
                        for fallback in [
                            Velocity::ZERO,
                            Velocity::new(0.0, 0.0, v.omega_max),
                            Velocity::new(0.0, 0.0, -v.omega_max),
                        ] {
                            // Exact translational rest comes only with level flight (the snap
                            // zeroes all three together; a wire state at rest trims level).
                            if vx == 0.0 && vy == 0.0 && (bank, roll_rate) != (0.0, 0.0) {
                                continue;
                            }
                            let start = State { x: 0.0, y: 0.0, heading: 0.3, velocity: Velocity::new(vx, vy, omega) };
                            let bound = braking_distance_bound(&v, &start.velocity, dt);
                            let mut p = Pose::new(start).with_attitude(Attitude { roll_rate, bank });
                            let (mut path, mut steps) = (0.0, 0);
                            while p.state.velocity.vx != 0.0 || p.state.velocity.vy != 0.0 {
                                let q = r.step(&p, &fallback);
                                path += (q.state.x - p.state.x).hypot(q.state.y - p.state.y);
                                p = q;
                                steps += 1;
                                assert!(steps < 2000, "no rest from {start:?}");
                            }
                            assert_eq!(p.attitude, Attitude::default(), "at rest level, from {start:?}");
                            worst_ratio = worst_ratio.max(path / bound);
                            worst_time = worst_time.max(steps as f64 * dt);
                        }
                    }
                }
            }
        }
        assert!(worst_ratio <= 1.0, "a braking path {worst_ratio} times its bound");
        assert!(worst_time <= time_bound, "braking took {worst_time} s, bound {time_bound} s");
        eprintln!(
            "state-space braking: path at most {worst_ratio:.3} of its bound, {worst_time:.1} s of {time_bound:.1} s"
        );
    }
}
