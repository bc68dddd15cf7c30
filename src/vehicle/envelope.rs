//! The turn-rate envelope of paper Eq. 13: below the transition speed the vehicle turns like a
//! helicopter (up to `omega_max`); above it the turn is coordinated, tan(bank) = vx * omega / g, so the
//! bank limit caps the rate.

use serde::{Deserialize, Serialize};

use crate::vehicle::limits::{G, Vehicle};

/// How Eq. 13 is read above the transition speed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvelopeReading {
    /// |omega| <= g tan(bank_max) / vx at the current speed, capped at omega_max (our default).
    #[default]
    Coordinated,
    /// The paper's literal form: g tan(bank_max) / vx_max, one constant for every speed above v_c.
    Paper,
}

/// Largest |omega| (rad/s) the vehicle can fly at forward speed `vx` (m/s).
pub fn turn_limit(v: &Vehicle, vx: f64, reading: EnvelopeReading) -> f64 {
    TurnEnvelope::new(v, reading).limit(vx)
}

/// Eq. 13 with its constants worked out once, for the rollout loop.
#[derive(Clone, Copy, Debug)]
pub struct TurnEnvelope {
    transition_speed: f64,
    omega_max: f64,
    /// g tan(bank_max), m/s^2: the lateral acceleration of a turn at the bank limit.
    g_tan_bank: f64,
    /// The paper's reading replaces vx by vx_max.
    fixed_speed: Option<f64>,
}

impl TurnEnvelope {
    pub fn new(v: &Vehicle, reading: EnvelopeReading) -> Self {
        TurnEnvelope {
            transition_speed: v.transition_speed,
            omega_max: v.omega_max,
            g_tan_bank: G * v.bank_max.tan(),
            fixed_speed: (reading == EnvelopeReading::Paper).then_some(v.vx_max),
        }
    }

    #[inline]
    pub fn limit(&self, vx: f64) -> f64 {
        if vx <= self.transition_speed {
            return self.omega_max;
        }
        (self.g_tan_bank / self.fixed_speed.unwrap_or(vx)).min(self.omega_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thirty_metres_per_second_at_twenty_degrees_is_about_6_8_deg_per_s() {
        let v = Vehicle::default();
        let limit = turn_limit(&v, 30.0, EnvelopeReading::Coordinated).to_degrees();
        // 9.80665 * tan(20 deg) / 30 = 0.11898 rad/s = 6.817 deg/s
        assert!((limit - 6.817).abs() < 0.01, "{limit}");
    }

    #[test]
    fn sixty_metres_per_second_gives_the_handling_qualities_figure_of_about_4_deg_per_s() {
        let v = Vehicle { vx_max: 60.0, ..Vehicle::default() };
        let limit = turn_limit(&v, 60.0, EnvelopeReading::Coordinated).to_degrees();
        assert!((limit - 3.41).abs() < 0.01, "{limit}");
    }

    #[test]
    fn hover_side_of_transition_keeps_full_rate_and_the_edge_is_a_step() {
        let v = Vehicle::default();
        assert_eq!(turn_limit(&v, 0.0, EnvelopeReading::Coordinated), v.omega_max);
        assert_eq!(turn_limit(&v, 15.0, EnvelopeReading::Coordinated), v.omega_max);
        // Just above 15 m/s: 9.80665 * 0.36397 / 15.001 = 0.2379 rad/s = 13.63 deg/s < 20 deg/s.
        let above = turn_limit(&v, 15.001, EnvelopeReading::Coordinated).to_degrees();
        assert!((above - 13.63).abs() < 0.01, "{above}");
    }

    #[test]
    fn paper_reading_is_constant_above_transition() {
        let v = Vehicle::default();
        let a = turn_limit(&v, 16.0, EnvelopeReading::Paper);
        let b = turn_limit(&v, 29.0, EnvelopeReading::Paper);
        assert_eq!(a, b);
        assert!((a.to_degrees() - 6.817).abs() < 0.01);
    }
}
