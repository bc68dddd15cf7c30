//! The search space of one planning cycle: V_s (velocity limits, Eq. 4) ∩ V_d (the dynamic window,
//! Eq. 6), cut by the turn envelope (Eq. 13), by a norm speed limit if the vehicle has one, and by
//! the mode. The three planners differ only here.
//! V_a (Eq. 5, admissibility) is checked on the rollouts, in `planner`.

use serde::{Deserialize, Serialize};

use crate::vehicle::{Command, Response, Velocity};

/// Which region of the (vx, vy, omega) space a planner searches.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Low-speed envelope only: vx in [vx_min, v_c], vy free, omega = 0 (heading held).
    Holonomic,
    /// vy = 0, vx over its whole range, omega inside the turn envelope (Fox et al.'s DWA).
    Nonholonomic,
    /// Both: below v_c vy and omega free; above v_c vy = 0 and omega inside the envelope.
    #[default]
    Hybrid,
}

impl Mode {
    pub const ALL: [Mode; 3] = [Mode::Holonomic, Mode::Nonholonomic, Mode::Hybrid];
    pub fn name(self) -> &'static str {
        match self {
            Mode::Holonomic => "holonomic",
            Mode::Nonholonomic => "nonholonomic",
            Mode::Hybrid => "hybrid",
        }
    }
}

/// How long the dynamic window of Eq. 6 looks ahead.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindowReading {
    /// Half-width a_max * horizon, as the paper writes Eq. 6 (default).
    #[default]
    Horizon,
    /// Half-width a_max * dt, as in Fox et al.
    ControlPeriod,
}

/// Grid resolutions of the search.
#[derive(Clone, Copy, Debug)]
pub struct Resolution {
    /// m/s, for vx and vy.
    pub speed: f64,
    /// rad/s.
    pub turn_rate: f64,
}

/// Multiples of `step` in `[lo, hi]`, anchored at zero so that 0 and the limits' round values are hit
/// exactly whatever the current state.
fn grid(lo: f64, hi: f64, step: f64) -> impl Iterator<Item = f64> {
    let eps = 1e-9 * step;
    let k0 = ((lo - eps) / step).ceil() as i64;
    let k1 = ((hi + eps) / step).floor() as i64;
    (k0..=k1).map(move |k| k as f64 * step)
}

/// Every candidate command of one cycle, in a fixed order (vx, then vy, then omega, ascending).
/// The stop command is always included, even outside the window: the safety argument needs it.
pub fn candidates(
    mode: Mode,
    response: &Response,
    current: &Velocity,
    res: Resolution,
    window_time: f64,
    out: &mut Vec<Command>,
) {
    out.clear();
    let v = &response.vehicle;
    let vc = v.transition_speed;
    let (vx_lo, vx_hi) =
        ((current.vx - v.ax_max * window_time).max(v.vx_min), (current.vx + v.ax_max * window_time).min(v.vx_max));
    let (vy_lo, vy_hi) =
        ((current.vy - v.ay_max * window_time).max(-v.vy_max), (current.vy + v.ay_max * window_time).min(v.vy_max));
    let (om_lo, om_hi) = (
        (current.omega - v.omega_dot_max * window_time).max(-v.omega_max),
        (current.omega + v.omega_dot_max * window_time).min(v.omega_max),
    );
    for vx in grid(vx_lo, vx_hi, res.speed) {
        let low_speed = vx <= vc;
        if mode == Mode::Holonomic && !low_speed {
            break;
        }
        let limit = response.turn_limit(vx);
        let lateral = mode == Mode::Holonomic || (mode == Mode::Hybrid && low_speed);
        let turning = mode != Mode::Holonomic;
        let vys: Vec<f64> = if lateral {
            grid(vy_lo, vy_hi, res.speed).collect()
        } else if vy_lo <= 0.0 && vy_hi >= 0.0 {
            vec![0.0]
        } else {
            vec![]
        };
        for &vy in vys.iter().filter(|&&vy| v.within_speed(vx, vy)) {
            if turning {
                for omega in grid(om_lo.max(-limit), om_hi.min(limit), res.turn_rate) {
                    out.push(Velocity::new(vx, vy, omega));
                }
            } else {
                out.push(Velocity::new(vx, vy, 0.0));
            }
        }
    }
    for f in fallbacks(mode, v) {
        if !out.contains(&f) {
            out.push(f);
        }
    }
}

/// The commands that are always candidates, inside the window or not: the ways to come to rest that
/// the braking check tries (`rollout::RolloutSetup::can_stop`). Stopping straight ahead, and, for the
/// modes that may turn, stopping while turning at the hover rate either way: an aircraft heading
/// for a wall often cannot stop short of it but can curve away while it slows down. Each is held as
/// one command, so the rest of a fallback path is that same command again: the safety induction
/// needs exactly that.
pub fn fallbacks(mode: Mode, v: &crate::vehicle::Vehicle) -> Vec<Command> {
    match mode {
        Mode::Holonomic => vec![Velocity::ZERO],
        // An outline turning on the spot sweeps the disc that holds it: it brakes straight.
        Mode::Nonholonomic | Mode::Hybrid if v.footprint.is_some() => vec![Velocity::ZERO],
        Mode::Nonholonomic | Mode::Hybrid => {
            vec![Velocity::ZERO, Velocity::new(0.0, 0.0, v.omega_max), Velocity::new(0.0, 0.0, -v.omega_max)]
        }
    }
}

/// The most candidates `mode` can produce in any state with a window of `window_time` seconds: what
/// the request caps are checked against before any work starts. The smaller of the whole search
/// space and what a window of that width can hold on the grid (so that a fine grid with a narrow
/// window, the DWA of the textbooks, is counted at the few hundred it evaluates).
pub fn max_candidates(mode: Mode, response: &Response, res: Resolution, window_time: f64) -> usize {
    let mut out = Vec::new();
    candidates(mode, response, &Velocity::ZERO, res, f64::INFINITY, &mut out);
    (out.len() as f64).min(window_bound(mode, &response.vehicle, res, window_time)) as usize
}

/// Grid points a window of `window_time` seconds can hold in any state, an upper bound: per axis the
/// window is 2 a T wide, which holds at most 2 a T / resolution + 2 grid values, plus the fallbacks.
pub fn window_bound(mode: Mode, v: &crate::vehicle::Vehicle, res: Resolution, window_time: f64) -> f64 {
    let axis = |a: f64, r: f64| (2.0 * a * window_time / r).floor() + 2.0;
    let (vx, vy, omega) = (axis(v.ax_max, res.speed), axis(v.ay_max, res.speed), axis(v.omega_dot_max, res.turn_rate));
    let grid = match mode {
        Mode::Holonomic => vx * vy,
        Mode::Nonholonomic => vx * omega,
        Mode::Hybrid => vx * vy * omega,
    };
    grid + fallbacks(mode, v).len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::EnvelopeReading;
    use crate::vehicle::Vehicle;

    fn setup() -> (Response, Resolution) {
        let r = Response::new(&Vehicle::default(), 0.2, EnvelopeReading::Coordinated);
        (r, Resolution { speed: 1.0, turn_rate: 1f64.to_radians() })
    }

    #[test]
    fn paper_defaults_give_the_expected_counts_per_mode() {
        let (r, res) = setup();
        // Holonomic: vx 0..15 (16 values) x vy -5..5 (11) x omega 0.
        assert_eq!(max_candidates(Mode::Holonomic, &r, res, f64::INFINITY), 16 * 11);
        // The turning fallbacks (0, 0, +-omega_max) are on the grid already.
        // Non-holonomic: vx 0..15 with 41 rates, then above 15 m/s floor(limit in deg/s) on each side.
        let high: usize = (16..=30)
            .map(|vx| 2 * (9.80665 * 20f64.to_radians().tan() / vx as f64).to_degrees().floor() as usize + 1)
            .sum();
        assert_eq!(max_candidates(Mode::Nonholonomic, &r, res, f64::INFINITY), 16 * 41 + high);
        assert_eq!(max_candidates(Mode::Hybrid, &r, res, f64::INFINITY), 16 * 11 * 41 + high);
    }

    #[test]
    fn window_bounds_follow_eq_6() {
        let (r, res) = setup();
        let mut out = Vec::new();
        // Control-period window at 10 m/s: vx in [10 - 0.8, 10 + 0.8] -> {10} on a 1 m/s grid (and
        // the three fallbacks).
        candidates(Mode::Nonholonomic, &r, &Velocity::new(10.0, 0.0, 0.0), res, 0.2, &mut out);
        assert!(out.iter().all(|c| c.vx == 10.0 || (c.vx == 0.0 && c.vy == 0.0)));
        assert_eq!(out.len(), 25 + 3);
        // omega within 0 +- 60 deg/s^2 * 0.2 s = 12 deg/s: 25 rates.
        assert_eq!(out.iter().filter(|c| c.vx == 10.0).count(), 25);
        assert!(out.contains(&Velocity::ZERO), "stop must always be a candidate");
        // Horizon window (5 s) from hover: vx up to 20 m/s.
        candidates(Mode::Hybrid, &r, &Velocity::ZERO, res, 5.0, &mut out);
        let top = out.iter().map(|c| c.vx).fold(0.0, f64::max);
        assert_eq!(top, 20.0);
    }

    #[test]
    fn every_mode_stays_in_its_space() {
        let (r, res) = setup();
        let mut out = Vec::new();
        for mode in Mode::ALL {
            candidates(mode, &r, &Velocity::new(12.0, 1.0, 0.1), res, 5.0, &mut out);
            for c in &out {
                assert!(c.omega.abs() <= r.turn_limit(c.vx) + 1e-12);
                match mode {
                    Mode::Holonomic => assert!(c.omega == 0.0 && c.vx <= 15.0),
                    Mode::Nonholonomic => assert_eq!(c.vy, 0.0),
                    Mode::Hybrid => assert!(c.vx <= 15.0 || c.vy == 0.0),
                }
            }
        }
    }
}
