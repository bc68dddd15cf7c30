//! Vehicle presets by airframe: `"vehicle": {"preset": "quadrotor", ...}` starts from the kind's
//! defaults, and every field the request gives overrides them. The values are typical of the class
//! (a small multicopter, a light helicopter, a tiltrotor, a quadplane), not of any one aircraft;
//! docs/vehicle.md lists them. Applied on the JSON, before the vehicle is read, as are its
//! defaults that follow other fields.

use serde_json::{Map, Value, json};

use super::ApiError;
use crate::vehicle::Vehicle;

pub const NAMES: [&str; 4] = ["quadrotor", "helicopter", "tiltrotor", "vtol_fixed_wing"];

/// A preset's fields (SI units, radians), as a request's `vehicle` object.
pub fn fields(name: &str) -> Option<Value> {
    let deg = f64::to_radians;
    Some(match name {
        // Flies any way it points as fast forward as sideways and backward, and no faster on a
        // diagonal (its limit is a norm): the transition speed is its top speed, so the hybrid's
        // fixed-wing regime never binds.
        "quadrotor" => {
            json!({"speed_max": 15.0, "vx_max": 15.0, "vx_min": -15.0, "vy_max": 15.0, "ax_max": 5.0, "ay_max": 5.0,
            "omega_max": deg(90.0), "omega_dot_max": deg(180.0), "bank_max": deg(35.0), "transition_speed": 15.0,
            "radius": 0.5, "tau_x": 0.5, "tau_y": 0.5, "tau_omega": 0.2})
        }
        "helicopter" => json!({"vx_max": 40.0, "vx_min": -5.0, "vy_max": 8.0, "ax_max": 3.0, "ay_max": 3.0,
            "omega_max": deg(45.0), "omega_dot_max": deg(90.0), "bank_max": deg(30.0), "transition_speed": 15.0,
            "radius": 5.0, "tau_x": 1.5, "tau_y": 1.5, "tau_omega": 0.5}),
        "tiltrotor" => json!({"vx_max": 60.0, "vx_min": 0.0, "vy_max": 5.0, "ax_max": 3.0, "ay_max": 2.0,
            "omega_max": deg(20.0), "omega_dot_max": deg(40.0), "bank_max": deg(30.0), "transition_speed": 20.0,
            "radius": 4.0, "tau_x": 2.0, "tau_y": 2.0, "tau_omega": 0.8}),
        "vtol_fixed_wing" => json!({"vx_max": 25.0, "vx_min": 0.0, "vy_max": 4.0, "ax_max": 3.0, "ay_max": 2.0,
            "omega_max": deg(25.0), "omega_dot_max": deg(60.0), "bank_max": deg(30.0), "transition_speed": 14.0,
            "radius": 1.5, "tau_x": 1.5, "tau_y": 2.0, "tau_omega": 0.5}),
        _ => return None,
    })
}

/// Fills one `vehicle` object (given at `path`): its preset's fields under the ones it gives; the
/// per-axis limits it leaves out capped at a norm `speed_max` it gives; and a transition speed left
/// out lowered to a `vx_max` below it (a multicopter limited to 12 m/s is not refused because the
/// default transition speed is 15).
pub fn fill(vehicle: &mut Map<String, Value>, path: &str) -> Result<(), ApiError> {
    let given: Vec<String> = vehicle.keys().filter(|k| *k != "preset").cloned().collect();
    let left = |k: &str| !given.iter().any(|g| g == k);
    let number = |vehicle: &Map<String, Value>, k: &str| vehicle.get(k).and_then(Value::as_f64);
    if let Some(name) = vehicle.remove("preset") {
        let known = name.as_str().and_then(fields);
        let Some(Value::Object(base)) = known else {
            return Err(ApiError::invalid(format!("{path}.preset"), format!("is one of {}", NAMES.join(", "))));
        };
        // A multicopter's speed limit is one number, the norm: its per-axis limits and its
        // transition speed follow a speed_max (or else a vx_max) the request gives.
        if name == "quadrotor"
            && let Some(top) = number(vehicle, "speed_max").or(number(vehicle, "vx_max"))
        {
            for (k, v) in
                [("speed_max", top), ("vx_max", top), ("vx_min", -top), ("vy_max", top), ("transition_speed", top)]
            {
                vehicle.entry(k).or_insert(json!(v));
            }
        }
        for (k, v) in base {
            vehicle.entry(k).or_insert(v);
        }
        // A backward limit or a transition speed left to the preset never exceeds the forward limit.
        if left("vx_min")
            && let (Some(top), Some(back)) = (number(vehicle, "vx_max"), number(vehicle, "vx_min"))
            && back < -top
        {
            vehicle.insert("vx_min".into(), json!(-top));
        }
        if left("transition_speed")
            && let (Some(top), Some(vc)) = (number(vehicle, "vx_max"), number(vehicle, "transition_speed"))
            && vc > top
        {
            vehicle.insert("transition_speed".into(), json!(top));
        }
    }
    // A norm the request gives caps the per-axis limits it leaves to the defaults or the preset.
    if !left("speed_max")
        && let Some(top) = number(vehicle, "speed_max")
        && top > 0.0
    {
        let d = Vehicle::default();
        for (k, default) in [("vx_max", d.vx_max), ("vy_max", d.vy_max), ("transition_speed", d.transition_speed)] {
            if left(k) && number(vehicle, k).unwrap_or(default) > top {
                vehicle.insert(k.into(), json!(top));
            }
        }
        if left("vx_min") && number(vehicle, "vx_min").unwrap_or(d.vx_min) < -top {
            vehicle.insert("vx_min".into(), json!(-top));
        }
    }
    if !vehicle.contains_key("transition_speed")
        && let Some(top) = number(vehicle, "vx_max")
        && top < Vehicle::default().transition_speed
        && top > 0.0
    {
        vehicle.insert("transition_speed".into(), json!(top));
    }
    Ok(())
}

/// [`fill`] for every vehicle of a body: its own, a scenario's request's, a fleet's members'.
pub fn fill_body(body: &mut Value) -> Result<(), ApiError> {
    let at = |v: &mut Value, path: &str| match v.get_mut("vehicle") {
        Some(Value::Object(vehicle)) => fill(vehicle, &format!("{path}vehicle")),
        _ => Ok(()),
    };
    at(body, "")?;
    if let Some(r) = body.get_mut("request") {
        at(r, "request.")?;
    }
    if let Some(Value::Array(members)) = body.get_mut("vehicles") {
        for (i, m) in members.iter_mut().enumerate() {
            at(m, &format!("vehicles.{i}."))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_a_valid_vehicle_and_a_request_overrides_it() {
        for name in NAMES {
            let mut body = json!({"vehicle": {"preset": name, "radius": 0.9}});
            fill_body(&mut body).unwrap();
            let v: Vehicle = serde_json::from_value(body["vehicle"].clone()).unwrap();
            crate::api::validate::vehicle(&v).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(v.radius, 0.9);
        }
        let mut body = json!({"vehicle": {"preset": "jet"}});
        assert_eq!(fill_body(&mut body).unwrap_err().field.as_deref(), Some("vehicle.preset"));
        let mut body = json!({"vehicle": {"vx_max": 12}});
        fill_body(&mut body).unwrap();
        assert_eq!(body["vehicle"]["transition_speed"], 12.0);
    }

    fn filled(vehicle: Value) -> Vehicle {
        let mut body = json!({ "vehicle": vehicle });
        fill_body(&mut body).unwrap();
        serde_json::from_value(body["vehicle"].clone()).unwrap()
    }

    #[test]
    fn a_norm_caps_the_limits_left_out_and_a_quadrotor_has_one_speed_limit() {
        // The quadrotor's one number, given as either field: the per-axis limits follow it.
        for key in ["speed_max", "vx_max"] {
            let v = filled(json!({"preset": "quadrotor", key: 12.0}));
            assert_eq!(
                (v.speed_max, v.vx_max, v.vx_min, v.vy_max, v.transition_speed),
                (Some(12.0), 12.0, -12.0, 12.0, 12.0)
            );
        }
        assert_eq!(filled(json!({"preset": "quadrotor"})).speed_max, Some(15.0));
        // Any vehicle: a norm caps the preset's and the defaults' per-axis limits, not the given ones.
        let v = filled(json!({"preset": "helicopter", "speed_max": 10.0, "vy_max": 12.0}));
        assert_eq!((v.vx_max, v.vx_min, v.vy_max, v.transition_speed), (10.0, -5.0, 12.0, 10.0));
        let v = filled(json!({"speed_max": 8.0}));
        assert_eq!((v.vx_max, v.vy_max, v.transition_speed), (8.0, 5.0, 8.0));
        crate::api::validate::vehicle(&v).unwrap();
        // Without a norm nothing changes: the paper's vehicle has none.
        assert_eq!(filled(json!({})), Vehicle::default());
        // The same through the edge's parse, which fills a body only when it names what to fill.
        let body = br#"{"vehicle": {"speed_max": 8}, "world": {}, "start": {"position": [0, 0]}, "goal": {"position": [50, 0]}}"#;
        let req: crate::api::SimulateRequest = crate::api::parse(body).unwrap();
        assert_eq!((req.vehicle.speed_max, req.vehicle.vx_max, req.vehicle.transition_speed), (Some(8.0), 8.0, 8.0));
    }
}
