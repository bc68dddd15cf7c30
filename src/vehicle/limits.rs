//! What the aircraft can do: its speed, acceleration and turn limits (paper Table 1) and the
//! constants of our response model, as a request gives them.

use serde::{Deserialize, Serialize};

/// Standard gravity, m/s^2.
pub const G: f64 = 9.80665;

/// Vehicle limits and response constants. Missing fields take the paper's Table 1 (and our additions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Vehicle {
    /// Maximum forward speed, m/s.
    pub vx_max: f64,
    /// Minimum forward speed, m/s (must be <= 0: the vehicle has to be able to stop).
    pub vx_min: f64,
    /// Maximum lateral speed magnitude, m/s.
    pub vy_max: f64,
    /// Horizontal speed limit as a norm, m/s: sqrt(vx^2 + vy^2) stays at or below it, commanded and
    /// flown, as a multicopter autopilot limits its horizontal velocity (PX4's MPC_XY_VEL_MAX).
    /// The per-axis limits still hold inside it. Left out: the per-axis limits alone, so that
    /// `vx_max` forward and `vy_max` sideways together fly faster than either.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_max: Option<f64>,
    /// Maximum forward acceleration, m/s^2.
    pub ax_max: f64,
    /// Maximum lateral acceleration, m/s^2.
    pub ay_max: f64,
    /// Maximum turn rate, rad/s.
    pub omega_max: f64,
    /// Maximum turn acceleration, rad/s^2.
    pub omega_dot_max: f64,
    /// Maximum bank angle used by the lateral controller, rad.
    pub bank_max: f64,
    /// Speed (m/s) above which the vehicle flies like an aircraft: coordinated turns, no lateral speed.
    pub transition_speed: f64,
    /// Footprint radius, m: clearance is measured from this circle. With a `footprint` it is not
    /// used ([`reach`](Self::reach), the outline's farthest vertex, takes its place), though a
    /// request's value must still be positive.
    pub radius: f64,
    /// The footprint as a polygon in the body frame (x forward, y starboard, m), convex or not,
    /// holding the body origin. Clearance is then measured from it, exactly near contact. Left out:
    /// the disc of `radius`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub footprint: Option<crate::world::Outline>,
    /// Keep-out distance beyond the footprint, m: the planner keeps at least this much clearance
    /// (its braking check proves the footprint widened by it clear), like nav2's inflation radius
    /// but hard. Clearances are still reported from the footprint. Left out: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub margin: f64,
    /// Time constants of the response lags, s (ours, not the paper's).
    pub tau_x: f64,
    pub tau_y: f64,
    pub tau_omega: f64,
    /// Which response model flies the vehicle (docs/vehicle.md, "The state-space model"). Left out of
    /// replies when it is the default, so that replies for the lags stay the bytes they were.
    #[serde(skip_serializing_if = "ResponseModel::is_lags")]
    pub model: ResponseModel,
    /// A range sensor on board (a lidar): in a simulated flight, the planner knows only what it has
    /// seen so far. Left out: the planner is handed the whole map.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor: Option<RangeSensor>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Vehicle {
    /// Radius (m) of the disc about the body origin that holds the footprint: `radius`, or the
    /// outline's farthest vertex. Far from obstacles the planner measures this disc; near contact,
    /// an outline itself.
    pub fn reach(&self) -> f64 {
        self.footprint.as_ref().map_or(self.radius, |o| o.reach())
    }

    /// Radius (m) of the disc the planner keeps clear: the footprint widened by the margin.
    pub fn keep_out(&self) -> f64 {
        self.reach() + self.margin
    }
}

/// A planar range sensor at the vehicle's centre, looking along its heading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSensor {
    /// Field of view, rad, centred on the heading (up to 2 pi, all round).
    pub fov: f64,
    /// Farthest return, m.
    pub range: f64,
    /// Rays spread evenly over the field of view.
    pub rays: usize,
}

/// The response models a request can choose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(clap::ValueEnum), value(rename_all = "snake_case"))]
#[serde(rename_all = "snake_case")]
pub enum ResponseModel {
    /// Rate-limited first-order lags per channel (the default).
    #[default]
    Lags,
    /// The paper's linear lateral-directional model (Eq. 1 and 3) closed by TRC / bank-to-turn loops.
    StateSpace,
}

impl ResponseModel {
    pub fn is_lags(&self) -> bool {
        *self == ResponseModel::Lags
    }
}

impl Vehicle {
    /// Whether a body velocity lies inside the norm limit (always, without one), measured as
    /// replies measure a speed (`Velocity::speed`, a hypot), so that none reads above the limit.
    #[inline]
    pub fn within_speed(&self, vx: f64, vy: f64) -> bool {
        self.speed_max.is_none_or(|s| vx.hypot(vy) <= s)
    }

    /// The lateral speed (m/s) below which the autopilot counts a side-step as done and may leave
    /// TRC: `LATERAL_SNAP_FRACTION` of vy_max, 0.1 m/s for the paper's vehicle (docs/vehicle.md,
    /// "The response model").
    pub fn trc_exit_speed(&self) -> f64 {
        (super::response::LATERAL_SNAP_FRACTION * self.vy_max).max(super::response::SNAP_SPEED)
    }
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            vx_max: 30.0,
            vx_min: 0.0,
            vy_max: 5.0,
            speed_max: None,
            ax_max: 4.0,
            ay_max: 4.0,
            omega_max: 20f64.to_radians(),
            omega_dot_max: 60f64.to_radians(),
            bank_max: 20f64.to_radians(),
            transition_speed: 15.0,
            radius: 1.5,
            footprint: None,
            margin: 0.0,
            tau_x: 1.0,
            tau_y: 2.0,
            tau_omega: 0.5,
            model: ResponseModel::Lags,
            sensor: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    struct Body {
        #[allow(dead_code)]
        vehicle: Vehicle,
    }

    #[test]
    fn the_model_is_chosen_by_name_left_out_when_default_and_a_wrong_name_is_refused_by_field() {
        let v: Vehicle = serde_json::from_str(r#"{"model": "state_space"}"#).unwrap();
        assert_eq!(v.model, ResponseModel::StateSpace);
        assert_eq!(serde_json::to_value(&v).unwrap()["model"], "state_space");
        // The default stays out of replies, so replies for the lags keep their bytes.
        assert!(serde_json::to_value(Vehicle::default()).unwrap().get("model").is_none());
        let e = crate::api::parse::<Body>(br#"{"vehicle": {"model": "rigid_body"}}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("vehicle.model"));
        assert!(e.message.contains("lags") && e.message.contains("state_space"), "{}", e.message);
    }
}
