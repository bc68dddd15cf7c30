//! Positions in latitude and longitude, read into the local frame before the typed request is.
//!
//! A request with `"origin": {"lat", "lon"}` may give any position as `{"lat": deg, "lon": deg}`
//! instead of `[x, y]`, and its world may hold `geojson` (see [`super::geojson`]). Both are turned
//! into local metres here, on the JSON, so that the typed request, its validation and the planner
//! see one frame only; each position is checked where it stands and named by its path.

use serde_json::{Map, Value};

use super::error::ApiError;
use super::geojson;
use crate::geo::{Origin, Tangent};

/// Farthest a position given in latitude and longitude may lie from the origin, m: the tangent
/// plane keeps distances to 0.5 m over 50 km, and to 4 m over this (see `geo`).
pub const MAX_RANGE: f64 = 100_000.0;

/// Whether a body may hold anything to localise: a quick look at its bytes for the keys that
/// start it, so that a request in metres (a 4-million-cell costmap) is read once, not twice.
pub fn mentions_geography(bytes: &[u8]) -> bool {
    let has = |key: &[u8]| bytes.windows(key.len()).any(|w| w == key);
    // An origin has a "lat" of its own; "origin" alone is also an occupancy grid's or a scan's.
    has(b"\"lat\"") || has(b"\"geojson\"")
}

/// Turns every `{"lat", "lon"}` position of `body` and its world's `geojson` into local metres
/// about the body's `origin` (or `fallback`, the origin a stream context already holds). A
/// scenario file (`{"name", "request"}`) is its request's.
pub fn localize(body: &mut Value, fallback: Option<Origin>) -> Result<(), ApiError> {
    if let Some(Value::Object(fields)) =
        body.as_object_mut().filter(|b| b.contains_key("name")).and_then(|b| b.get_mut("request"))
    {
        let mut request = Value::Object(std::mem::take(fields));
        let result = localize_at(&mut request, fallback, "request.");
        *body.get_mut("request").expect("just read") = request;
        return result;
    }
    localize_at(body, fallback, "")
}

fn localize_at(body: &mut Value, fallback: Option<Origin>, prefix: &str) -> Result<(), ApiError> {
    let Value::Object(fields) = body else { return Ok(()) };
    let origin = match fields.get("origin") {
        Some(o) => Some(origin(o, &format!("{prefix}origin"))?),
        None => fallback,
    };
    let tangent = origin.map(Tangent::new);
    // The zones go in after the walk: their positions are GeoJSON's, not ours.
    let doc = match fields.get_mut("world") {
        Some(Value::Object(world)) => world.remove("geojson"),
        _ => None,
    };
    let path = format!("{prefix}world.geojson");
    if doc.is_some() && tangent.is_none() {
        return Err(ApiError::invalid(
            path,
            "GeoJSON is in longitude and latitude: give the request an origin ({\"lat\": deg, \"lon\": deg})",
        ));
    }
    for (key, value) in fields.iter_mut() {
        if key != "origin" {
            positions(value, tangent.as_ref(), &format!("{prefix}{key}"))?;
        }
    }
    if let (Some(doc), Some(t)) = (doc, &tangent) {
        let Some(Value::Object(world)) = fields.get_mut("world") else { unreachable!("the geojson came from it") };
        geojson::add_to_world(world, &doc, t, &path)?;
    }
    Ok(())
}

/// `lat` and `lon` beside each predicted position of a plan.
pub fn locate_plan(reply: &mut super::PlanReply, origin: Origin) {
    let t = Tangent::new(origin);
    for p in &mut reply.predicted {
        let (lat, lon) = t.lat_lon(p.position);
        (p.lat, p.lon) = (Some(lat), Some(lon));
    }
}

/// `lat` and `lon` beside each position of a flight's trajectory.
pub fn locate_flight(reply: &mut super::SimulateReply, origin: Origin) {
    let t = Tangent::new(origin);
    for p in &mut reply.trajectory {
        let (lat, lon) = t.lat_lon(p.position);
        (p.lat, p.lon) = (Some(lat), Some(lon));
    }
}

/// The request's origin, checked.
pub fn origin(v: &Value, path: &str) -> Result<Origin, ApiError> {
    let o: Origin = serde_json::from_value(v.clone()).map_err(|e| {
        ApiError::invalid(path, format!("must be {{\"lat\": deg, \"lon\": deg}} with an optional \"alt\" (m): {e}"))
    })?;
    latitude(&format!("{path}.lat"), o.lat)?;
    longitude(&format!("{path}.lon"), o.lon)?;
    super::validate::finite(&format!("{path}.alt"), o.alt)?;
    Ok(o)
}

pub fn latitude(path: &str, lat: f64) -> Result<(), ApiError> {
    if (-90.0..=90.0).contains(&lat) {
        Ok(())
    } else {
        Err(ApiError::invalid(path, format!("a latitude is -90 to 90 degrees, got {lat}")))
    }
}

pub fn longitude(path: &str, lon: f64) -> Result<(), ApiError> {
    if (-180.0..=180.0).contains(&lon) {
        Ok(())
    } else {
        Err(ApiError::invalid(path, format!("a longitude is -180 to 180 degrees, got {lon}")))
    }
}

/// The local position of a latitude and longitude, refused beyond [`MAX_RANGE`] or on the far side
/// of the earth (where the plane would fold it onto a near point).
pub fn to_local(t: &Tangent, lat: f64, lon: f64, path: &str) -> Result<[f64; 2], ApiError> {
    let [n, e, d] = t.ned(lat, lon, t.origin.alt);
    let range = n.hypot(e);
    if range > MAX_RANGE || d > MAX_RANGE {
        return Err(ApiError::invalid(
            path,
            format!(
                "lies {:.0} km from the origin, beyond the {} km the local plane is good for: put the origin nearer",
                range.max(d) / 1e3,
                MAX_RANGE / 1e3
            ),
        ));
    }
    Ok([n, e])
}

/// Replaces each `{"lat", "lon"}` object under `v` by `[x, y]`.
fn positions(v: &mut Value, t: Option<&Tangent>, path: &str) -> Result<(), ApiError> {
    match v {
        Value::Object(fields) if fields.contains_key("lat") || fields.contains_key("lon") => {
            *v = position(fields, t, path)?;
        }
        Value::Object(fields) => {
            for (key, value) in fields.iter_mut() {
                positions(value, t, &format!("{path}.{key}"))?;
            }
        }
        Value::Array(items) => {
            for (i, value) in items.iter_mut().enumerate() {
                positions(value, t, &format!("{path}.{i}"))?;
            }
        }
        _ => {}
    }
    Ok(())
}

fn position(fields: &Map<String, Value>, t: Option<&Tangent>, path: &str) -> Result<Value, ApiError> {
    if let Some(extra) = fields.keys().find(|k| *k != "lat" && *k != "lon") {
        return Err(ApiError::invalid(
            format!("{path}.{extra}"),
            "a position in latitude and longitude is {\"lat\": deg, \"lon\": deg} and nothing else",
        ));
    }
    let number = |key: &str| -> Result<f64, ApiError> {
        let field = format!("{path}.{key}");
        let v =
            fields.get(key).ok_or_else(|| ApiError::invalid(&field, "missing: a position needs both lat and lon"))?;
        v.as_f64().ok_or_else(|| ApiError::invalid(&field, "must be a number of degrees"))
    };
    let (lat, lon) = (number("lat")?, number("lon")?);
    latitude(&format!("{path}.lat"), lat)?;
    longitude(&format!("{path}.lon"), lon)?;
    let Some(t) = t else {
        return Err(ApiError::invalid(
            path,
            "a position in latitude and longitude needs the request's origin ({\"lat\": deg, \"lon\": deg}), the local frame's zero",
        ));
    };
    let [x, y] = to_local(t, lat, lon, path)?;
    Ok(Value::from(vec![x, y]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_position_needs_an_origin_and_a_latitude_in_range() {
        let mut body: Value = serde_json::json!({"state": {"position": {"lat": 47.0, "lon": 8.0}}});
        let e = localize(&mut body, None).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("state.position"));
        let mut body: Value =
            serde_json::json!({"origin": {"lat": 47.0, "lon": 8.0}, "goal": {"position": {"lat": 91.0, "lon": 8.0}}});
        let e = localize(&mut body, None).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("goal.position.lat"));
        let mut body: Value = serde_json::json!({"origin": {"lat": -95.0, "lon": 8.0}});
        assert_eq!(localize(&mut body, None).unwrap_err().field.as_deref(), Some("origin.lat"));
        let mut body: Value =
            serde_json::json!({"origin": {"lat": 47.0, "lon": 8.0}, "goal": {"position": {"lat": 48.0, "lon": 8.0}}});
        assert!(localize(&mut body, None).unwrap_err().message.contains("111 km"));
    }

    #[test]
    fn positions_become_metres_about_the_origin() {
        let mut body: Value = serde_json::json!({
            "origin": {"lat": 47.0, "lon": 8.0},
            "state": {"position": {"lat": 47.001, "lon": 8.0}},
            "world": {"obstacles": [{"type": "polygon", "vertices": [{"lat": 47.0, "lon": 8.001}, [0, 0], [5, 5]]}]}
        });
        localize(&mut body, None).unwrap();
        let north = body["state"]["position"][0].as_f64().unwrap();
        assert!((north - 111.2).abs() < 0.1, "{north}");
        let east = body["world"]["obstacles"][0]["vertices"][0][1].as_f64().unwrap();
        assert!((east - 76.0).abs() < 0.1, "{east}");
        assert_eq!(body["origin"]["lat"], 47.0);
    }
}
