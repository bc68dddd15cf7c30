//! `world.geojson`: no-fly zones and a fly-inside fence from an RFC 7946 document, as web maps and
//! ground stations draw them ([longitude, latitude] positions, rings closed on their first point).
//!
//! - A Polygon or MultiPolygon is a no-fly zone, its holes left free.
//! - A Point with `properties.radius` (m) is a circular zone.
//! - A Polygon with `properties.kind` `"inclusion"` is the fence the vehicle stays inside. It is
//!   laid down as an obstacle like any other: a polygon covering the box around the fence, with
//!   the fence as its hole, so the rollouts, the braking check and the exact referee keep off its
//!   edge the way they keep off a zone's. The world's `bounds` become that box if none are given.
//!
//! The zones join `world.obstacles` in local metres, after the obstacles given there.

use serde_json::{Map, Value, json};

use super::error::ApiError;
use super::located::{latitude, longitude, to_local};
use crate::geo::Tangent;

/// How far the fence's covering polygon reaches past the fence's box (and the bounds), m.
const FENCE_SKIRT: f64 = 1.0;

#[derive(Default)]
struct Zones {
    obstacles: Vec<Value>,
    /// The fence's ring, and the path it was given at.
    fence: Option<(Vec<[f64; 2]>, String)>,
}

/// Adds the zones and fence of `doc` (given at `path`) to `world`, a world object whose other
/// positions are already in metres.
pub fn add_to_world(world: &mut Map<String, Value>, doc: &Value, t: &Tangent, path: &str) -> Result<(), ApiError> {
    let mut zones = Zones::default();
    object(doc, t, path, &mut zones)?;
    if let Some((fence, _)) = &zones.fence {
        let mut b = bounds_of(fence);
        if let Some(given) = world.get("bounds") {
            let corner = |key: &str| -> Option<[f64; 2]> { serde_json::from_value(given.get(key)?.clone()).ok() };
            // Bounds that do not read are left for the typed request to refuse, naming them.
            if let (Some(min), Some(max)) = (corner("min"), corner("max")) {
                b = ([b.0[0].min(min[0]), b.0[1].min(min[1])], [b.1[0].max(max[0]), b.1[1].max(max[1])]);
            }
        } else {
            world.insert("bounds".into(), json!({"min": b.0, "max": b.1}));
        }
        let (lo, hi) = ([b.0[0] - FENCE_SKIRT, b.0[1] - FENCE_SKIRT], [b.1[0] + FENCE_SKIRT, b.1[1] + FENCE_SKIRT]);
        let cover = vec![lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]];
        zones.obstacles.push(json!({"type": "polygon", "vertices": cover, "holes": [fence]}));
    }
    let list = world.entry("obstacles").or_insert_with(|| Value::Array(Vec::new()));
    // Not a list: the typed request names `world.obstacles`.
    if let Value::Array(items) = list {
        items.extend(zones.obstacles);
    }
    Ok(())
}

fn bounds_of(ring: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    ring.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    })
}

fn kind<'a>(v: &'a Value, path: &str) -> Result<&'a str, ApiError> {
    v.get("type").and_then(Value::as_str).ok_or_else(|| {
        ApiError::invalid(
            format!("{path}.type"),
            "a GeoJSON object names its type (FeatureCollection, Feature, Polygon, ...)",
        )
    })
}

fn object(v: &Value, t: &Tangent, path: &str, out: &mut Zones) -> Result<(), ApiError> {
    match kind(v, path)? {
        "FeatureCollection" => {
            let features = v.get("features").and_then(Value::as_array).ok_or_else(|| {
                ApiError::invalid(format!("{path}.features"), "a FeatureCollection holds a list of features")
            })?;
            for (i, f) in features.iter().enumerate() {
                let at = format!("{path}.features.{i}");
                if kind(f, &at)? != "Feature" {
                    return Err(ApiError::invalid(format!("{at}.type"), "a FeatureCollection's members are Features"));
                }
                object(f, t, &at, out)?;
            }
            Ok(())
        }
        "Feature" => {
            let properties = match v.get("properties") {
                None | Some(Value::Null) => None,
                Some(Value::Object(p)) => Some(p),
                Some(_) => return Err(ApiError::invalid(format!("{path}.properties"), "must be an object or null")),
            };
            match v.get("geometry") {
                Some(Value::Null) | None => Ok(()),
                Some(g) => geometry(g, properties, t, path, &format!("{path}.geometry"), out),
            }
        }
        _ => geometry(v, None, t, path, path, out),
    }
}

/// One geometry, with its feature's `properties` (given at `feature`, if it has one).
fn geometry(
    g: &Value,
    properties: Option<&Map<String, Value>>,
    t: &Tangent,
    feature: &str,
    path: &str,
    out: &mut Zones,
) -> Result<(), ApiError> {
    let coordinates =
        || g.get("coordinates").ok_or_else(|| ApiError::invalid(format!("{path}.coordinates"), "missing"));
    let inclusion = match properties.and_then(|p| p.get("kind")) {
        None => false,
        Some(Value::String(k)) if k == "inclusion" => true,
        Some(Value::String(k)) if k == "exclusion" => false,
        Some(_) => {
            return Err(ApiError::invalid(
                format!("{feature}.properties.kind"),
                "is \"inclusion\" (a fence to stay inside) or \"exclusion\" (a no-fly zone, the default)",
            ));
        }
    };
    match kind(g, path)? {
        "Polygon" => polygon(coordinates()?, inclusion, t, &format!("{path}.coordinates"), out),
        "MultiPolygon" => {
            let parts = list(
                coordinates()?,
                &format!("{path}.coordinates"),
                "a MultiPolygon's coordinates are a list of polygons",
            )?;
            for (k, p) in parts.iter().enumerate() {
                polygon(p, inclusion, t, &format!("{path}.coordinates.{k}"), out)?;
            }
            Ok(())
        }
        "Point" => {
            if inclusion {
                return Err(ApiError::invalid(format!("{feature}.properties.kind"), "a fence is a Polygon"));
            }
            let centre = position(coordinates()?, t, &format!("{path}.coordinates"))?;
            let radius = properties.and_then(|p| p.get("radius")).and_then(Value::as_f64);
            let Some(radius) = radius.filter(|r| r.is_finite() && *r > 0.0) else {
                return Err(ApiError::invalid(
                    format!("{feature}.properties.radius"),
                    "a Point is a zone with a radius: give the Feature properties.radius, m, above 0",
                ));
            };
            out.obstacles.push(json!({"type": "circle", "center": centre, "radius": radius}));
            Ok(())
        }
        "GeometryCollection" => {
            let members = g.get("geometries").and_then(Value::as_array).ok_or_else(|| {
                ApiError::invalid(format!("{path}.geometries"), "a GeometryCollection holds a list of geometries")
            })?;
            for (k, m) in members.iter().enumerate() {
                geometry(m, properties, t, feature, &format!("{path}.geometries.{k}"), out)?;
            }
            Ok(())
        }
        other => Err(ApiError::invalid(
            format!("{path}.type"),
            format!("a {other} is not a zone: zones are Polygon, MultiPolygon and Point (with properties.radius)"),
        )),
    }
}

fn list<'a>(v: &'a Value, path: &str, what: &str) -> Result<&'a Vec<Value>, ApiError> {
    v.as_array().ok_or_else(|| ApiError::invalid(path, what))
}

/// A polygon's rings (given at `path`): the first its outline, the rest its holes.
fn polygon(v: &Value, inclusion: bool, t: &Tangent, path: &str, out: &mut Zones) -> Result<(), ApiError> {
    let rings = list(v, path, "a polygon's coordinates are a list of linear rings")?;
    if rings.is_empty() {
        return Err(ApiError::invalid(path, "a polygon needs its outer ring"));
    }
    let mut local = Vec::with_capacity(rings.len());
    for (k, r) in rings.iter().enumerate() {
        local.push(ring(r, t, &format!("{path}.{k}"))?);
    }
    let refs: Vec<&[[f64; 2]]> = local.iter().map(Vec::as_slice).collect();
    super::validate::rings(path, &refs)?;
    let outer = local.remove(0);
    if inclusion {
        if let Some((_, first)) = &out.fence {
            return Err(ApiError::invalid(
                path,
                format!("a second inclusion fence: one fence per world (the first is at {first})"),
            ));
        }
        out.fence = Some((outer, path.to_string()));
        // Holes in a fence are places to keep out of.
        for hole in local {
            out.obstacles.push(json!({"type": "polygon", "vertices": hole}));
        }
    } else if local.is_empty() {
        out.obstacles.push(json!({"type": "polygon", "vertices": outer}));
    } else {
        out.obstacles.push(json!({"type": "polygon", "vertices": outer, "holes": local}));
    }
    Ok(())
}

/// A linear ring: four or more positions, the last the first again; local, without the repeat.
fn ring(v: &Value, t: &Tangent, path: &str) -> Result<Vec<[f64; 2]>, ApiError> {
    let points = list(v, path, "a linear ring is a list of positions")?;
    if points.len() < 4 {
        return Err(ApiError::invalid(
            path,
            format!("a linear ring has 4 or more positions (a triangle closes on its first), got {}", points.len()),
        ));
    }
    if points.first() != points.last() {
        return Err(ApiError::invalid(path, "a linear ring ends on its first position (RFC 7946, 3.1.6)"));
    }
    let mut out = Vec::with_capacity(points.len() - 1);
    for (i, p) in points[..points.len() - 1].iter().enumerate() {
        out.push(position(p, t, &format!("{path}.{i}"))?);
    }
    Ok(out)
}

/// A GeoJSON position, `[longitude, latitude]` (an altitude after them is allowed and not used).
fn position(v: &Value, t: &Tangent, path: &str) -> Result<[f64; 2], ApiError> {
    let numbers: Option<Vec<f64>> = v.as_array().map(|a| a.iter().map(Value::as_f64).collect()).unwrap_or(None);
    let Some(p) = numbers.filter(|p| p.len() == 2 || p.len() == 3) else {
        return Err(ApiError::invalid(path, "a position is [longitude, latitude] in degrees (an altitude may follow)"));
    };
    longitude(&format!("{path}.0"), p[0])?;
    latitude(&format!("{path}.1"), p[1])?;
    to_local(t, p[1], p[0], path)
}
