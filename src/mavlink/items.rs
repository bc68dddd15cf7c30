//! What an autopilot's mission and fence items mean to the planner: waypoints become a route,
//! fence items a GeoJSON document (inclusion polygon or circle, exclusion polygons and circles)
//! that `api::geojson` lays down as obstacles, and OBSTACLE_DISTANCE a range scan.
//!
//! Frames: the autopilot's local NED frame is the planner's (x north, y east, m); `Tangent` is
//! that frame's origin on the ellipsoid.

use mavlink::dialects::common::{MISSION_ITEM_INT_DATA, MavCmd, MavFrame, OBSTACLE_DISTANCE_DATA};
use serde_json::{Value, json};

use crate::geo::Tangent;
use crate::rollout::Goal;
use crate::world::ObstacleShape;

/// Acceptance radius of a waypoint that gives none (param2 = 0), m.
pub const DEFAULT_RADIUS: f64 = 5.0;
/// Sides of the polygon that stands for a circular fence: inscribed, so it lies inside the circle.
const CIRCLE_SIDES: usize = 36;

/// The horizontal position (m, local) of a mission item, if its frame is one we read: global
/// frames in 1e-7 degrees, the local NED frame in 1e-4 m.
fn position(item: &MISSION_ITEM_INT_DATA, t: &Tangent) -> Option<[f64; 2]> {
    match item.frame {
        // The _INT frames are deprecated synonyms that autopilots still send.
        #[allow(deprecated)]
        MavFrame::MAV_FRAME_GLOBAL
        | MavFrame::MAV_FRAME_GLOBAL_INT
        | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
        | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => Some(t.local(item.x as f64 * 1e-7, item.y as f64 * 1e-7)),
        MavFrame::MAV_FRAME_LOCAL_NED => Some([item.x as f64 * 1e-4, item.y as f64 * 1e-4]),
        _ => None,
    }
}

/// The route of a mission: its NAV_WAYPOINT items in order, each with its acceptance radius
/// (param2); other items (takeoff, loiter, land, DO commands) are not flown by the planner. Also
/// the mission sequence number of each waypoint, for MISSION_ITEM_REACHED.
pub fn route(items: &[MISSION_ITEM_INT_DATA], t: &Tangent) -> (Vec<Goal>, Vec<u16>) {
    let mut route = Vec::new();
    let mut seqs = Vec::new();
    for item in items.iter().filter(|i| i.command == MavCmd::MAV_CMD_NAV_WAYPOINT) {
        if let Some(position) = position(item, t) {
            let radius = if item.param2 > 0.0 { item.param2 as f64 } else { DEFAULT_RADIUS };
            route.push(Goal { position, radius, then: None });
            seqs.push(item.seq);
        }
    }
    (route, seqs)
}

/// The fence items as a GeoJSON FeatureCollection in degrees (the planner's `world.geojson`):
/// consecutive polygon vertices of one kind, as many as param1 counts, make a polygon; a circle
/// is its centre and radius (param1, m). Items it cannot read are skipped.
pub fn fence(items: &[MISSION_ITEM_INT_DATA], t: &Tangent) -> Value {
    let lon_lat = |p: [f64; 2]| {
        let (lat, lon) = t.lat_lon(p);
        json!([lon, lat])
    };
    let ring = |points: &[[f64; 2]]| {
        let mut r: Vec<Value> = points.iter().map(|p| lon_lat(*p)).collect();
        r.push(r[0].clone());
        Value::Array(r)
    };
    let mut features = Vec::new();
    let mut k = 0;
    while k < items.len() {
        let item = &items[k];
        let kind = match item.command {
            MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION | MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION => {
                "inclusion"
            }
            _ => "exclusion",
        };
        match item.command {
            MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION | MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION => {
                let n = (item.param1 as usize).max(1);
                let vertices: Vec<[f64; 2]> = items[k..(k + n).min(items.len())]
                    .iter()
                    .filter(|v| v.command == item.command)
                    .filter_map(|v| position(v, t))
                    .collect();
                if vertices.len() >= 3 {
                    features.push(json!({"type": "Feature", "properties": {"kind": kind},
                        "geometry": {"type": "Polygon", "coordinates": [ring(&vertices)]}}));
                }
                k += n;
                continue;
            }
            MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION | MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION => {
                if let Some(c) = position(item, t)
                    && item.param1 > 0.0
                {
                    let r = item.param1 as f64;
                    if kind == "inclusion" {
                        let circle: Vec<[f64; 2]> = (0..CIRCLE_SIDES)
                            .map(|i| {
                                let a = std::f64::consts::TAU * i as f64 / CIRCLE_SIDES as f64;
                                [c[0] + r * a.cos(), c[1] + r * a.sin()]
                            })
                            .collect();
                        features.push(json!({"type": "Feature", "properties": {"kind": kind},
                            "geometry": {"type": "Polygon", "coordinates": [ring(&circle)]}}));
                    } else {
                        features.push(json!({"type": "Feature", "properties": {"radius": r},
                            "geometry": {"type": "Point", "coordinates": lon_lat(c)}}));
                    }
                }
            }
            _ => {}
        }
        k += 1;
    }
    json!({"type": "FeatureCollection", "features": features})
}

/// OBSTACLE_DISTANCE as a range scan from `at` (m, local) with the vehicle's `heading` (rad): its
/// distances (cm) counted clockwise from the body's forward axis (MAV_FRAME_BODY_FRD, the
/// default) or from north (MAV_FRAME_LOCAL_NED); UINT16_MAX is unknown and a distance past
/// max_distance is no obstacle, neither a return.
pub fn scan(o: &OBSTACLE_DISTANCE_DATA, at: [f64; 2], heading: f64) -> Option<ObstacleShape> {
    let increment = if o.increment_f > 0.0 { o.increment_f as f64 } else { o.increment as f64 };
    if increment <= 0.0 || o.max_distance == 0 {
        return None;
    }
    let (range_min, range_max) = (o.min_distance as f64 / 100.0, o.max_distance as f64 / 100.0);
    let ranges =
        o.distances.iter().map(|&d| (d != u16::MAX && d <= o.max_distance).then_some(d as f64 / 100.0)).collect();
    let facing = if o.frame == MavFrame::MAV_FRAME_LOCAL_NED { 0.0 } else { heading };
    Some(ObstacleShape::Scan {
        origin: at,
        heading: facing,
        angle_min: (o.angle_offset as f64).to_radians(),
        angle_increment: increment.to_radians(),
        ranges,
        range_min,
        // Returns at max_distance itself count: the scan takes ranges below range_max.
        range_max: range_max + 1e-3,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::Origin;

    fn item(seq: u16, command: MavCmd, frame: MavFrame, p: [f64; 3], t: &Tangent) -> MISSION_ITEM_INT_DATA {
        let (lat, lon) = t.lat_lon([p[0], p[1]]);
        MISSION_ITEM_INT_DATA {
            seq,
            command,
            frame,
            param1: p[2] as f32,
            param2: p[2] as f32,
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            ..Default::default()
        }
    }

    #[test]
    fn waypoints_become_a_route_and_the_fence_obstacles() {
        let t = Tangent::new(Origin { lat: -35.36, lon: 149.16, alt: 0.0 });
        let global = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        let mission = [
            item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, global, [0.0, 0.0, 0.0], &t),
            item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, global, [100.0, 20.0, 0.0], &t),
            MISSION_ITEM_INT_DATA {
                seq: 2,
                command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                frame: MavFrame::MAV_FRAME_LOCAL_NED,
                param2: 3.0,
                x: 2_000_000,
                y: -500_000,
                ..Default::default()
            },
        ];
        let (route, seqs) = route(&mission, &t);
        assert_eq!(seqs, [1, 2]);
        // 1e-7 degrees is 1.1 cm: the items' own resolution.
        assert!((route[0].position[0] - 100.0).abs() < 0.02 && (route[0].position[1] - 20.0).abs() < 0.02);
        assert_eq!((route[0].radius, route[1].position, route[1].radius), (DEFAULT_RADIUS, [200.0, -50.0], 3.0));
        let inclusion = MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
        let fence = [
            item(0, inclusion, global, [-50.0, -50.0, 4.0], &t),
            item(1, inclusion, global, [-50.0, 150.0, 4.0], &t),
            item(2, inclusion, global, [250.0, 150.0, 4.0], &t),
            item(3, inclusion, global, [250.0, -50.0, 4.0], &t),
            item(4, MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, global, [150.0, 0.0, 10.0], &t),
        ];
        let mut world = serde_json::Map::new();
        crate::api::geojson::add_to_world(&mut world, &super::fence(&fence, &t), &t, "fence").unwrap();
        let world: crate::api::WorldSpec = serde_json::from_value(Value::Object(world)).unwrap();
        let kinds: Vec<&str> = world.obstacles.iter().map(|o| o.shape.type_name()).collect();
        assert_eq!(kinds, ["circle", "polygon"], "the no-fly circle, then the cover round the fence");
        let b = world.bounds.unwrap();
        assert!((b.min[0] + 50.0).abs() < 0.05 && (b.max[1] - 150.0).abs() < 0.05, "{b:?}");
    }

    #[test]
    fn obstacle_distance_is_a_scan_clockwise_from_the_nose() {
        let mut o = OBSTACLE_DISTANCE_DATA { increment: 5, min_distance: 20, max_distance: 3000, ..Default::default() };
        o.distances = [u16::MAX; 72];
        o.distances[0] = 1000;
        o.distances[18] = 3001;
        o.distances[36] = 250;
        let Some(ObstacleShape::Scan { heading, angle_increment, ranges, range_max, .. }) = scan(&o, [5.0, 5.0], 0.5)
        else {
            panic!("a scan")
        };
        assert_eq!((heading, ranges[0], ranges[18], ranges[36], ranges[1]), (0.5, Some(10.0), None, Some(2.5), None));
        assert!((angle_increment - 5f64.to_radians()).abs() < 1e-12 && range_max > 30.0);
        o.frame = MavFrame::MAV_FRAME_LOCAL_NED;
        assert!(matches!(scan(&o, [0.0, 0.0], 0.5), Some(ObstacleShape::Scan { heading: 0.0, .. })));
    }
}
