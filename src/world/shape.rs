//! One obstacle: its wire description and the geometry that answers distance queries (parry2d for
//! the drawn shapes, ring searches for the sensors' grids and points).

use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::{Cuboid, Polyline};
use parry2d_f64::utils::point_in_poly2d;
use serde::{Deserialize, Serialize};

use super::cells::{Cells, GridData, Unknown, default_occupied_threshold};
use super::points::{Points, scan_returns};

/// An obstacle as it appears on the wire.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleShape {
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    /// `size` is `[length along x, width along y]` before `rotation` (rad, clockwise like heading).
    Rectangle {
        center: [f64; 2],
        size: [f64; 2],
        #[serde(default)]
        rotation: f64,
    },
    /// A simple polygon (not self-intersecting), convex or concave, vertices in either order;
    /// `holes`, simple polygons inside it and apart, are free space.
    Polygon {
        vertices: Vec<[f64; 2]>,
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        holes: Vec<Vec<[f64; 2]>>,
    },
    /// nav_msgs/OccupancyGrid in our frame (see `cells`): every cell at or above
    /// `occupied_threshold` (0-100) is a square obstacle; unknown cells (-1) are free unless
    /// `unknown` is `obstacle`.
    OccupancyGrid {
        origin: [f64; 2],
        resolution: f64,
        width: usize,
        height: usize,
        data: GridData,
        #[serde(default = "default_occupied_threshold")]
        occupied_threshold: i8,
        #[serde(default)]
        unknown: Unknown,
    },
    /// sensor_msgs/LaserScan's fields: each range in [range_min, range_max) is a point obstacle.
    /// Angles (rad) are measured like heading, clockwise from the sensor's `heading`; `null` is no
    /// return.
    Scan {
        origin: [f64; 2],
        #[serde(default)]
        heading: f64,
        angle_min: f64,
        angle_increment: f64,
        ranges: Vec<Option<f64>>,
        #[serde(default)]
        range_min: f64,
        range_max: f64,
    },
    /// Zero-size obstacles: the footprint keeps the clearance.
    Points {
        points: Vec<[f64; 2]>,
    },
}

impl ObstacleShape {
    /// Whether this shape comes from a sensor (grid, scan, points): many small pieces, built into
    /// the clearance field by a distance transform rather than one by one.
    pub fn is_sensed(&self) -> bool {
        matches!(self, ObstacleShape::OccupancyGrid { .. } | ObstacleShape::Scan { .. } | ObstacleShape::Points { .. })
    }

    /// The wire's `type` of this shape.
    pub fn type_name(&self) -> &'static str {
        match self {
            ObstacleShape::Circle { .. } => "circle",
            ObstacleShape::Rectangle { .. } => "rectangle",
            ObstacleShape::Polygon { .. } => "polygon",
            ObstacleShape::OccupancyGrid { .. } => "occupancy_grid",
            ObstacleShape::Scan { .. } => "scan",
            ObstacleShape::Points { .. } => "points",
        }
    }
}

/// Axis-aligned rectangle in world metres; as map bounds, a fence the footprint must stay inside.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

impl Bounds {
    /// The smallest box that holds `points`; None if there are none.
    pub fn around<'a>(points: impl IntoIterator<Item = &'a [f64; 2]>) -> Option<Bounds> {
        points.into_iter().map(|p| Bounds { min: *p, max: *p }).reduce(|a, b| a.union(&b))
    }

    pub fn union(&self, o: &Bounds) -> Bounds {
        Bounds {
            min: [self.min[0].min(o.min[0]), self.min[1].min(o.min[1])],
            max: [self.max[0].max(o.max[0]), self.max[1].max(o.max[1])],
        }
    }
    pub fn expanded(&self, m: f64) -> Bounds {
        Bounds { min: [self.min[0] - m, self.min[1] - m], max: [self.max[0] + m, self.max[1] + m] }
    }
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.min[0] && x <= self.max[0] && y >= self.min[1] && y <= self.max[1]
    }
    /// Distance from a point to this box, 0 inside.
    pub fn outside_distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.min[0] - x).max(x - self.max[0]).max(0.0);
        let dy = (self.min[1] - y).max(y - self.max[1]).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }
    /// Signed distance to the fence: positive inside the box, negative outside.
    pub fn inside_distance(&self, x: f64, y: f64) -> f64 {
        if self.contains(x, y) {
            (x - self.min[0]).min(self.max[0] - x).min(y - self.min[1]).min(self.max[1] - y)
        } else {
            -self.outside_distance(x, y)
        }
    }
}

#[derive(Clone, Debug)]
enum Geometry {
    Circle { center: [f64; 2], radius: f64 },
    Rectangle { iso: Isometry<f64>, cuboid: Cuboid },
    Polygon { outline: Polyline, vertices: Vec<Point<f64>>, holes: Vec<Vec<Point<f64>>> },
    Cells(Cells),
    Points(Points),
}

/// What a sensed obstacle is made of, for the clearance field's distance transform.
pub enum Sensed<'a> {
    Cells(&'a Cells),
    Points(&'a Points),
}

/// An obstacle ready for distance queries.
#[derive(Clone, Debug)]
pub struct Obstacle {
    pub shape: ObstacleShape,
    geometry: Geometry,
    aabb: Bounds,
}

impl Obstacle {
    /// Builds the query shape. Validation (finite numbers, positive sizes, simple polygons) happens at
    /// the edge, in `api::validate`; this only refuses what would make the geometry meaningless.
    pub fn new(shape: ObstacleShape) -> Result<Self, String> {
        let (geometry, aabb) = match &shape {
            ObstacleShape::Circle { center, radius } => (
                Geometry::Circle { center: *center, radius: *radius },
                Bounds { min: [center[0] - radius, center[1] - radius], max: [center[0] + radius, center[1] + radius] },
            ),
            ObstacleShape::Rectangle { center, size, rotation } => {
                // A positive parry angle takes +x toward +y: in our (north, east) frame that is
                // clockwise seen from above, the sense of heading.
                let iso = Isometry::new(Vector::new(center[0], center[1]), *rotation);
                let cuboid = Cuboid::new(Vector::new(size[0] / 2.0, size[1] / 2.0));
                let (c, s) = (rotation.cos(), rotation.sin());
                let hx = 0.5 * (size[0] * c.abs() + size[1] * s.abs());
                let hy = 0.5 * (size[0] * s.abs() + size[1] * c.abs());
                (
                    Geometry::Rectangle { iso, cuboid },
                    Bounds { min: [center[0] - hx, center[1] - hy], max: [center[0] + hx, center[1] + hy] },
                )
            }
            ObstacleShape::Polygon { vertices, holes } => {
                if vertices.len() < 3 || holes.iter().any(|h| h.len() < 3) {
                    return Err("a polygon and each hole need at least 3 vertices".into());
                }
                let ring = |r: &[[f64; 2]]| -> Vec<Point<f64>> { r.iter().map(|v| Point::new(v[0], v[1])).collect() };
                let pts = ring(vertices);
                // One polyline through every ring: the nearest edge, whichever ring it is on.
                let (mut all, mut indices) = (Vec::new(), Vec::new());
                for r in std::iter::once(vertices).chain(holes) {
                    let (start, n) = (all.len() as u32, r.len() as u32);
                    all.extend(ring(r));
                    indices.extend((0..n).map(|i| [start + i, start + (i + 1) % n]));
                }
                let outline = Polyline::new(all, Some(indices));
                let mut b = Bounds { min: vertices[0], max: vertices[0] };
                for v in vertices {
                    b = b.union(&Bounds { min: *v, max: *v });
                }
                let holes = holes.iter().map(|h| ring(h)).collect();
                (Geometry::Polygon { outline, vertices: pts, holes }, b)
            }
            ObstacleShape::OccupancyGrid { origin, resolution, width, height, data, occupied_threshold, unknown } => {
                if data.0.len() != width * height {
                    return Err(format!("data holds {} cells, not width * height = {}", data.0.len(), width * height));
                }
                let cells = Cells::new(*origin, *resolution, *width, *height, &data.0, *occupied_threshold, *unknown);
                let b = cells.aabb().unwrap_or(Bounds { min: *origin, max: *origin });
                (Geometry::Cells(cells), b)
            }
            ObstacleShape::Scan { origin, heading, angle_min, angle_increment, ranges, range_min, range_max } => {
                let points = Points::new(scan_returns(
                    *origin,
                    *heading,
                    *angle_min,
                    *angle_increment,
                    ranges,
                    *range_min,
                    *range_max,
                ));
                let b = points.aabb().unwrap_or(Bounds { min: *origin, max: *origin });
                (Geometry::Points(points), b)
            }
            ObstacleShape::Points { points } => {
                let points = Points::new(points.clone());
                let b = points.aabb().unwrap_or(Bounds { min: [0.0, 0.0], max: [0.0, 0.0] });
                (Geometry::Points(points), b)
            }
        };
        Ok(Obstacle { shape, geometry, aabb })
    }

    /// Box around the obstacle. A grid with no occupied cell or a scan with no return has none to
    /// speak of: then a point where it was given, which is infinitely far from everything.
    pub fn aabb(&self) -> Bounds {
        self.aabb
    }

    /// The cells or points of a sensed obstacle (grid, scan, points).
    pub fn sensed(&self) -> Option<Sensed<'_>> {
        match &self.geometry {
            Geometry::Cells(c) => Some(Sensed::Cells(c)),
            Geometry::Points(p) => Some(Sensed::Points(p)),
            _ => None,
        }
    }

    /// Centre and radius (m), if this is a circle: the shape whose distances have a closed form.
    pub fn circle(&self) -> Option<([f64; 2], f64)> {
        match self.geometry {
            Geometry::Circle { center, radius } => Some((center, radius)),
            _ => None,
        }
    }

    /// The vertices of a rectangle or polygon (world frame), for the outline's exact distance.
    pub fn outline(&self) -> Option<Vec<[f64; 2]>> {
        match (&self.shape, &self.geometry) {
            (ObstacleShape::Rectangle { center, size, rotation }, _) => {
                let (s, c) = rotation.sin_cos();
                let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
                Some(
                    [[hx, hy], [hx, -hy], [-hx, -hy], [-hx, hy]]
                        .iter()
                        .map(|[bx, by]| [center[0] + bx * c - by * s, center[1] + bx * s + by * c])
                        .collect(),
                )
            }
            (_, Geometry::Polygon { vertices, .. }) => Some(vertices.iter().map(|p| [p.x, p.y]).collect()),
            _ => None,
        }
    }

    /// A polygon's holes (world frame); none for any other shape.
    pub fn holes(&self) -> &[Vec<[f64; 2]>] {
        match &self.shape {
            ObstacleShape::Polygon { holes, .. } => holes,
            _ => &[],
        }
    }

    /// Signed distance (m) from a point to this obstacle's surface, negative inside.
    pub fn signed_distance(&self, x: f64, y: f64) -> f64 {
        match &self.geometry {
            Geometry::Circle { center, radius } => {
                let (dx, dy) = (x - center[0], y - center[1]);
                (dx * dx + dy * dy).sqrt() - radius
            }
            Geometry::Rectangle { iso, cuboid } => {
                let p = Point::new(x, y);
                let proj = cuboid.project_point(iso, &p, false);
                let d = (proj.point - p).norm();
                if proj.is_inside { -d } else { d }
            }
            Geometry::Polygon { outline, vertices, holes } => {
                let p = Point::new(x, y);
                let d = outline.distance_to_point(&Isometry::identity(), &p, false);
                let inside = point_in_poly2d(&p, vertices) && !holes.iter().any(|h| point_in_poly2d(&p, h));
                if inside { -d } else { d }
            }
            Geometry::Cells(c) => c.signed_distance(x, y),
            Geometry::Points(p) => p.distance(x, y),
        }
    }

    /// Lowers each `out[k]` to the signed distance (m) at the node `(x, y_min + (j0 + k) h)`, when
    /// that is smaller: one column of the clearance field's nodes. Circles and rectangles take a loop the
    /// compiler vectorises (a drawn map is mostly those); other shapes go node by node, skipping
    /// nodes their box already shows to be no nearer.
    pub fn lower_column(&self, x: f64, (y_min, j0, h): (f64, usize, f64), out: &mut [f32]) {
        match &self.geometry {
            Geometry::Circle { center, radius } => {
                let dx = x - center[0];
                let dx2 = dx * dx;
                for (k, v) in out.iter_mut().enumerate() {
                    let dy = y_min + (j0 + k) as f64 * h - center[1];
                    *v = v.min(((dx2 + dy * dy).sqrt() - radius) as f32);
                }
            }
            Geometry::Rectangle { iso, cuboid } => {
                // In the rectangle's own frame a node is at |local| - half from its sides.
                let (c, s) = (iso.rotation.cos_angle(), iso.rotation.sin_angle());
                let (half_x, half_y) = (cuboid.half_extents.x, cuboid.half_extents.y);
                let (tx, ty) = (iso.translation.x, iso.translation.y);
                for (k, v) in out.iter_mut().enumerate() {
                    let (px, py) = (x - tx, y_min + (j0 + k) as f64 * h - ty);
                    let qx = (c * px + s * py).abs() - half_x;
                    let qy = (c * py - s * px).abs() - half_y;
                    let (ox, oy) = (qx.max(0.0), qy.max(0.0));
                    let d = (ox * ox + oy * oy).sqrt() + qx.max(qy).min(0.0);
                    *v = v.min(d as f32);
                }
            }
            _ => {
                for (k, v) in out.iter_mut().enumerate() {
                    let y = y_min + (j0 + k) as f64 * h;
                    if (*v as f64) > self.aabb.outside_distance(x, y) {
                        *v = v.min(self.signed_distance(x, y) as f32);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The field's column loop gives each node the distance `signed_distance` gives it, inside and
    /// out, for the shapes with their own loop (a rotated rectangle included) and the rest.
    #[test]
    fn a_column_holds_the_signed_distance_at_each_node() {
        let shapes = [
            ObstacleShape::Circle { center: [1.0, -0.5], radius: 1.5 },
            ObstacleShape::Rectangle { center: [0.5, 0.2], size: [3.0, 1.2], rotation: 0.7 },
            ObstacleShape::Rectangle { center: [-0.3, 0.0], size: [2.0, 4.0], rotation: -2.9 },
            ObstacleShape::Polygon {
                vertices: vec![[-2.0, -2.0], [2.0, -2.0], [0.0, 0.0], [2.0, 2.0], [-2.0, 2.0]],
                holes: Vec::new(),
            },
        ];
        for shape in shapes {
            let o = Obstacle::new(shape.clone()).unwrap();
            for i in 0..40 {
                let x = -5.0 + 0.25 * i as f64;
                let mut column = vec![f32::INFINITY; 40];
                o.lower_column(x, (-5.0, 3, 0.25), &mut column);
                for (k, v) in column.iter().enumerate() {
                    let y = -5.0 + (3 + k) as f64 * 0.25;
                    let d = o.signed_distance(x, y);
                    assert!((*v as f64 - d).abs() < 1e-5, "{shape:?} at ({x}, {y}): {v} vs {d}");
                }
            }
        }
    }

    /// The same shapes and the same relative point at the origin and a million metres out: the
    /// safety slack is 1 mm, so the distances must agree far closer than that everywhere a request
    /// may put them (coordinates up to 1e6 m are accepted).
    #[test]
    fn distances_hold_a_million_metres_from_the_origin() {
        let shapes = |o: f64| {
            vec![
                ObstacleShape::Rectangle { center: [o + 3.0, o - 2.0], size: [4.0, 1.5], rotation: 0.7 },
                ObstacleShape::Polygon {
                    holes: Vec::new(),
                    vertices: vec![
                        [o, o + 5.0],
                        [o + 6.0, o + 5.0],
                        [o + 6.0, o + 9.0],
                        [o + 3.0, o + 6.5],
                        [o, o + 9.0],
                    ],
                },
                ObstacleShape::Circle { center: [o - 4.0, o + 1.0], radius: 2.0 },
            ]
        };
        let far = 999_000.0;
        for (near, away) in shapes(0.0).into_iter().zip(shapes(far)) {
            let (near, away) = (Obstacle::new(near).unwrap(), Obstacle::new(away).unwrap());
            for (px, py) in [(0.3, 0.1), (1.37, -0.4), (3.0, 7.0), (-4.0, 3.5), (2.2, -1.9)] {
                let (a, b) = (near.signed_distance(px, py), away.signed_distance(far + px, far + py));
                assert!((a - b).abs() < 1e-6, "({px}, {py}): {a} at the origin, {b} at {far} m");
            }
        }
    }

    /// A square zone with a square hole: inside the hole is free (positive), between the rings
    /// is inside (negative), and the exact outline distance sees the hole's edges as walls.
    #[test]
    fn a_hole_is_free_space_with_walls() {
        let square = |c: f64, h: f64| vec![[c - h, c - h], [c + h, c - h], [c + h, c + h], [c - h, c + h]];
        let o = Obstacle::new(ObstacleShape::Polygon { vertices: square(0.0, 5.0), holes: vec![square(0.0, 2.0)] })
            .unwrap();
        for (x, y, want) in [(0.0, 0.0, 2.0), (-4.0, 0.0, -1.0), (-2.5, 0.0, -0.5), (7.0, 0.0, 2.0), (1.0, 1.5, 0.5)] {
            assert!((o.signed_distance(x, y) - want).abs() < 1e-12, "({x}, {y}): {}", o.signed_distance(x, y));
        }
        let distance = |poly: &[[f64; 2]]| super::super::outline::region_distance(poly, &square(0.0, 5.0), o.holes());
        assert!((distance(&square(0.0, 0.5)) - 1.5).abs() < 1e-12, "a body in the hole");
        assert_eq!(distance(&square(2.0, 0.5)), 0.0, "a body across the hole's edge");
        assert_eq!(distance(&square(3.5, 0.5)), 0.0, "a body inside the zone");
        let outside: Vec<[f64; 2]> = square(0.0, 0.5).iter().map(|p| [p[0] + 7.0, p[1]]).collect();
        assert!((distance(&outside) - 1.5).abs() < 1e-12, "a body outside the zone");
        let mut column = vec![f32::INFINITY; 41];
        o.lower_column(-0.5, (-10.0, 0, 0.5), &mut column);
        for (k, v) in column.iter().enumerate() {
            assert!((*v as f64 - o.signed_distance(-0.5, -10.0 + 0.5 * k as f64)).abs() < 1e-6);
        }
    }
}
