//! Defaults that follow the vehicle. Every planner setting measured in metres or m/s that a request
//! leaves out is derived here from the vehicle it describes, so that a robot-sized vehicle in a room of
//! posts and a 30 m/s helicopter over a city both fly with settings made for them. Each rule gives the
//! paper's Table 2 value exactly for the paper's vehicle (Table 1: vx_max 30 m/s, vy_max 5 m/s,
//! omega_max 20 deg/s, our v_c 15 m/s and 1.5 m footprint radius); the tests pin that.

use crate::vehicle::{G, Vehicle};

/// Grid step of vx and vy, m/s: the coarsest of vx_max / 30, v_c / 15 and vy_max / 5. The paper's
/// 1 m/s grid has 31 forward speeds, 16 of them at or below v_c, and 11 lateral speeds; this rule gives
/// any vehicle at most those counts, so no vehicle costs more per cycle than the paper's, and the
/// slower one gets a proportionally finer grid (a 2 m/s robot gets 0.2 m/s, not 1 m/s, which left it
/// three speeds).
pub fn speed_resolution(v: &Vehicle) -> f64 {
    (v.vx_max / 30.0).max(v.transition_speed.min(v.vx_max) / 15.0).max(v.vy_max / 5.0)
}

/// Grid step of omega, rad/s: omega_max / 20 (41 turn rates, as the paper's 1 deg/s at 20 deg/s).
pub fn turn_rate_resolution(v: &Vehicle) -> f64 {
    v.omega_max / 20.0
}

/// Clearance scale of the default objective, m: 8/3 footprint radii (4 m for the paper's vehicle).
/// A prototype on corridors 14-22 m wide found 3-5 m best for the 1.5 m footprint (larger scales
/// stopped every mode short of walls); gaps are sized by what flies through them, so the rule keeps
/// the same ratio to the footprint. It is the most the default objective asks for: where the
/// shortest path ahead leaves less room, it asks for that much (`critics::EscapeClearance`).
pub fn clearance_scale(v: &Vehicle) -> f64 {
    v.reach() * 8.0 / 3.0
}

/// Spacing of the clearance field, m: a sixth of the footprint radius (0.25 m for the paper's
/// vehicle). The field's lower bound gives away h / sqrt(2) of clearance, so this keeps that slack at
/// 12 % of the footprint whatever its size (0.25 m spacing cost a 0.25 m robot 70 % of its radius).
pub fn field_spacing(v: &Vehicle) -> f64 {
    v.reach() / 6.0
}

/// Spacing of the navigation grid, m: two thirds of the footprint radius (1 m for the paper's
/// vehicle), fine enough that a gap twice the footprint wide has a free node across it.
pub fn navigation_spacing(v: &Vehicle) -> f64 {
    v.reach() / 1.5
}

/// Stall rule: a flight has stalled when it gets no closer to the target by this many metres within
/// `stall_window` seconds; two thirds of the footprint radius (1 m for the paper's vehicle).
pub fn stall_progress(v: &Vehicle) -> f64 {
    v.reach() / 1.5
}

/// Seconds of the stall window: 10 s, or longer for a vehicle that needs longer to come back from
/// an overshoot (a fast aircraft that misses the target gains nothing while it turns round, and
/// shorter windows called such flights stalled seconds before they arrived): the quicker of a whole
/// turn at top speed in the coordinated envelope (turning at speed, it first gets closer again
/// where it passed, one circle on), and braking from top speed to rest, a half turn at the hover
/// rate and the flight back over the braking distance (24 s for the paper's vehicle). A half turn
/// at top speed, counted before, ends a turn circle's diameter away: a vehicle turning at 0.15
/// rad/s, 20 m/s, came round a wall's end too fast, looped back from 27 m past its target and was
/// called stalled at 41 s, heading back to it (`hdwa suite --seed 21 --vehicle`; docs/decisions.md,
/// "A stall is not an overshoot").
pub fn stall_window(v: &Vehicle) -> f64 {
    use std::f64::consts::{PI, TAU};
    let envelope = crate::envelope::turn_limit(v, v.vx_max, crate::envelope::EnvelopeReading::Coordinated);
    // Braking from vx_max and flying the braking distance back from rest take vx_max / ax each.
    let brake_and_return = 2.0 * v.vx_max / v.ax_max + PI / v.omega_max;
    (TAU / envelope).min(brake_and_return).max(10.0)
}

/// The lateral acceleration (m/s^2) the vehicle can use to get away from an obstacle at any speed:
/// the lateral channel at low speed, a banked turn at high speed; the weaker of the two.
pub fn escape_acceleration(v: &Vehicle) -> f64 {
    v.ay_max.min(G * v.bank_max.tan())
}

/// How long (s) the vehicle takes to start an escape once commanded: the quicker of its lateral and
/// turn-rate lags (0.5 s for ours). An escape displaces the vehicle by about a (t - lag)^2 / 2.
pub fn escape_lag(v: &Vehicle) -> f64 {
    v.tau_y.min(v.tau_omega)
}

/// Seconds a straightening rollout holds its command before it straightens out
/// (`rollout::Straighten`): twice the turn-rate lag (1 s for ours), long enough for a commanded turn
/// rate to build up and short beside the horizon. On suite seeds 5 and 6 (six maps per family),
/// 1 s against 2 s: the same arrivals, 2 s a little faster but with the median closest approach
/// back at the braking check's edge (0.2-0.3 m against 1.2-1.5 m for the hybrid planner).
pub fn straighten_after(v: &Vehicle) -> f64 {
    2.0 * v.tau_omega
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_vehicle_gets_the_papers_table_2() {
        let v = Vehicle::default();
        assert_eq!(speed_resolution(&v), 1.0);
        assert!((turn_rate_resolution(&v) - 1f64.to_radians()).abs() < 1e-15);
        assert_eq!(clearance_scale(&v), 4.0);
        assert_eq!(field_spacing(&v), 0.25);
        assert_eq!(navigation_spacing(&v), 1.0);
        assert_eq!(stall_progress(&v), 1.0);
        assert!((stall_window(&v) - (2.0 * 30.0 / 4.0 + 9.0)).abs() < 1e-9);
        assert_eq!(straighten_after(&v), 1.0);
    }

    #[test]
    fn a_slow_turner_is_given_a_whole_turn_to_come_back() {
        // 0.15 rad/s at 20 m/s (the envelope allows more): a whole turn is 42 s, braking from 20 m/s
        // at 1 m/s^2, a half turn and the way back 61 s.
        let v = Vehicle { vx_max: 20.0, ax_max: 1.0, omega_max: 0.15, ..Vehicle::default() };
        assert!((stall_window(&v) - std::f64::consts::TAU / 0.15).abs() < 1e-9, "{}", stall_window(&v));
    }

    #[test]
    fn a_small_vehicle_gets_a_finer_grid_but_no_more_candidates() {
        let v = Vehicle {
            vx_max: 2.0,
            vy_max: 1.0,
            transition_speed: 1.0,
            omega_max: 1.57,
            radius: 0.25,
            ..Vehicle::default()
        };
        let dv = speed_resolution(&v);
        assert!((dv - 0.2).abs() < 1e-12, "{dv}");
        assert!(v.vx_max / dv <= 30.0 + 1e-9 && 2.0 * v.vy_max / dv <= 10.0 + 1e-9);
        assert!(field_spacing(&v) < 0.05);
    }
}
