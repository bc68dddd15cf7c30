//! Obstacle maps: circles, rotated rectangles and simple polygons (concave allowed), and what sensors
//! give (occupancy grids, range scans, point sets), with optional map bounds that act as walls.
//! Coordinates are world-frame metres (x north, y east).
//!
//! Two ways to ask "how far is the nearest obstacle": [`World::distance`] is exact (parry2d, every
//! obstacle) and referees the simulation; [`ClearanceField`] is a sampled lower bound built once per map
//! that the planner uses millions of times per second.

mod cells;
mod edt;
mod field;
mod navigation;
pub mod outline;
mod points;
pub mod raycast;
mod rings;
mod shape;
mod traffic;

pub use cells::{GridData, Unknown};
pub use field::{ClearanceField, Grid};
pub use navigation::CostToGo;
pub use outline::Outline;
pub use shape::{Bounds, Obstacle, ObstacleShape, Sensed};
pub use traffic::{Announced, Mover, Traffic, closest_between};

/// An obstacle map.
#[derive(Clone, Debug)]
pub struct World {
    pub obstacles: Vec<Obstacle>,
    pub bounds: Option<Bounds>,
    /// Axis-aligned box around every obstacle, for cheap lower bounds far from them.
    extent: Option<Bounds>,
}

impl World {
    pub fn new(obstacles: Vec<Obstacle>, bounds: Option<Bounds>) -> Self {
        let extent = obstacles.iter().map(|o| o.aabb()).reduce(|a, b| a.union(&b));
        World { obstacles, bounds, extent }
    }

    /// Signed distance (m) from point `(x, y)` to the nearest obstacle surface or bound: positive in
    /// free space, negative inside an obstacle or outside the bounds. Exact.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let fence = self.bounds.as_ref().map_or(f64::INFINITY, |b| b.inside_distance(x, y));
        nearest(&self.obstacles, x, y, fence)
    }

    /// Distance (m) from `(x, y)` to the nearest obstacle, the bounds left out (what a sensor sees).
    pub fn obstacle_distance(&self, x: f64, y: f64) -> f64 {
        nearest(&self.obstacles, x, y, f64::INFINITY)
    }

    /// Box around every obstacle, if there is any.
    pub fn extent(&self) -> Option<&Bounds> {
        self.extent.as_ref()
    }
}

/// The smaller of `best` and the signed distance (m) from `(x, y)` to the nearest of `obstacles`.
/// An obstacle whose box is farther than the best so far cannot be nearer, and is skipped.
pub(crate) fn nearest<'a>(obstacles: impl IntoIterator<Item = &'a Obstacle>, x: f64, y: f64, mut best: f64) -> f64 {
    for o in obstacles {
        if o.aabb().outside_distance(x, y) < best {
            best = best.min(o.signed_distance(x, y));
        }
    }
    best
}

/// The cells at Chebyshev distance exactly `k` from cell `c` of a square grid (just `c` for k = 0):
/// the ring searches of grids and point buckets walk these outward from the query.
pub(crate) fn ring((ci, cj): (i64, i64), k: i64) -> impl Iterator<Item = (i64, i64)> {
    let sides = (-k..=k).flat_map(move |d| [(ci + d, cj - k), (ci + d, cj + k)]);
    let ends = (-k + 1..k).flat_map(move |d| [(ci - k, cj + d), (ci + k, cj + d)]);
    let centre = (k == 0).then_some((ci, cj));
    centre.into_iter().chain(sides.chain(ends).filter(move |_| k > 0))
}

/// Grid spacing (m) for a `width` x `height` m domain: the finest from `h_min` up whose node count,
/// (ceil(width / h) + 1) x (ceil(height / h) + 1), stays within `max_nodes`. Counted as built: from
/// the area alone, a thin domain (0.01 m x 1e6 m) came to 20 million nodes against a cap of 4.
pub fn grid_spacing(width: f64, height: f64, h_min: f64, max_nodes: usize) -> f64 {
    let nodes = |h: f64| ((width / h).ceil() + 1.0) * ((height / h).ceil() + 1.0);
    let mut h = h_min.max((width * height / max_nodes as f64).sqrt() * 1.01);
    while nodes(h) > max_nodes as f64 {
        h *= 1.25;
    }
    h
}

/// Smallest distance along the segment from `a` to `b`, given the (lower bounds of the) distances `da`
/// and `db` at its ends, refined by bisection with `dist` until it is known to within `tol` or proven
/// to be at least `enough`. Sound because a distance function is 1-Lipschitz: a point on the segment
/// at `s` from `a` is at least `da - s` and `db - (L - s)` from every obstacle, so the segment is at
/// least `(da + db - L) / 2` clear.
pub fn segment_clearance(
    dist: &impl Fn(f64, f64) -> f64,
    a: (f64, f64),
    b: (f64, f64),
    da: f64,
    db: f64,
    enough: f64,
    tol: f64,
) -> f64 {
    let ends = da.min(db);
    let len = ((b.0 - a.0) * (b.0 - a.0) + (b.1 - a.1) * (b.1 - a.1)).sqrt();
    let bound = ends.min(0.5 * (da + db - len));
    if bound >= enough || ends - bound <= tol {
        return bound;
    }
    let m = (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1));
    let dm = dist(m.0, m.1);
    let left = segment_clearance(dist, a, m, da, dm, enough, tol);
    if left <= tol.min(0.0) {
        return left;
    }
    left.min(segment_clearance(dist, m, b, dm, db, enough, tol))
}

/// [`segment_clearance`] for a body that also turns, from heading `a.2` to `b.2` the shorter way,
/// along the segment: `dist` is a function of the pose (x, y, heading). A point of the body
/// `reach` metres from its origin moves at most the segment's length plus `reach` times the turn,
/// so the same Lipschitz argument holds with that length.
#[allow(clippy::too_many_arguments)]
pub fn pose_segment_clearance(
    dist: &impl Fn(f64, f64, f64) -> f64,
    a: (f64, f64, f64),
    b: (f64, f64, f64),
    da: f64,
    db: f64,
    reach: f64,
    enough: f64,
    tol: f64,
) -> f64 {
    let turn = turn_between(a.2, b.2);
    let len = (b.0 - a.0).hypot(b.1 - a.1) + reach * turn.abs();
    let ends = da.min(db);
    let bound = ends.min(0.5 * (da + db - len));
    if bound >= enough || ends - bound <= tol {
        return bound;
    }
    let m = (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1), a.2 + 0.5 * turn);
    let dm = dist(m.0, m.1, m.2);
    let left = pose_segment_clearance(dist, a, m, da, dm, reach, enough, tol);
    if left <= tol.min(0.0) {
        return left;
    }
    left.min(pose_segment_clearance(dist, m, b, dm, db, reach, enough, tol))
}

/// The turn (rad, in [-pi, pi)) that takes heading `from` to heading `to` the shorter way.
pub fn turn_between(from: f64, to: f64) -> f64 {
    use std::f64::consts::PI;
    (to - from + PI).rem_euclid(2.0 * PI) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(x: f64, y: f64, r: f64) -> Obstacle {
        Obstacle::new(ObstacleShape::Circle { center: [x, y], radius: r }).unwrap()
    }

    #[test]
    fn exact_distance_to_circle_rectangle_and_concave_polygon() {
        let w = World::new(
            vec![
                circle(10.0, 0.0, 2.0),
                Obstacle::new(ObstacleShape::Rectangle { center: [0.0, 20.0], size: [4.0, 2.0], rotation: 0.0 })
                    .unwrap(),
                // An L-shaped (concave) building.
                Obstacle::new(ObstacleShape::Polygon {
                    holes: Vec::new(),
                    vertices: vec![
                        [-20.0, 0.0],
                        [-10.0, 0.0],
                        [-10.0, 2.0],
                        [-18.0, 2.0],
                        [-18.0, 10.0],
                        [-20.0, 10.0],
                    ],
                })
                .unwrap(),
            ],
            None,
        );
        assert!((w.distance(0.0, 0.0) - 8.0).abs() < 1e-4);
        // Rectangle spans x in [-2, 2], y in [19, 21].
        assert!((w.distance(0.0, 17.0) - 2.0).abs() < 1e-4);
        assert!((w.distance(0.0, 20.0) + 1.0).abs() < 1e-4);
        // In the notch of the L: nearest is the inner corner region, 2 m to the arm at y = 2.
        assert!((w.distance(-15.0, 4.0) - 2.0).abs() < 1e-4);
        // Inside the L's arm: negative.
        assert!(w.distance(-19.0, 5.0) < 0.0);
    }

    #[test]
    fn rotation_is_clockwise_like_heading() {
        // A 10 x 2 bar rotated 90 degrees clockwise lies along y (east).
        let o = Obstacle::new(ObstacleShape::Rectangle {
            center: [0.0, 0.0],
            size: [10.0, 2.0],
            rotation: std::f64::consts::FRAC_PI_2,
        })
        .unwrap();
        assert!(o.signed_distance(0.0, 4.0) < 0.0);
        assert!((o.signed_distance(4.0, 0.0) - 3.0).abs() < 1e-4);
    }

    #[test]
    fn bounds_are_walls() {
        let b = Bounds { min: [0.0, 0.0], max: [100.0, 50.0] };
        let w = World::new(vec![], Some(b));
        assert!((w.distance(10.0, 25.0) - 10.0).abs() < 1e-9);
        assert!(w.distance(-1.0, 25.0) < 0.0);
    }

    #[test]
    fn segment_clearance_finds_a_graze_between_samples() {
        let w = World::new(vec![circle(0.0, 0.0, 1.0)], None);
        let d = |x: f64, y: f64| w.distance(x, y);
        // A segment from (-10, 1.5) to (10, 1.5) passes 0.5 m from the circle; its ends are ~9 m clear.
        let c = segment_clearance(&d, (-10.0, 1.5), (10.0, 1.5), d(-10.0, 1.5), d(10.0, 1.5), f64::INFINITY, 0.01);
        assert!(c <= 0.5 + 1e-9 && c > 0.45, "{c}");
        let hit = segment_clearance(&d, (-10.0, 0.5), (10.0, 0.5), d(-10.0, 0.5), d(10.0, 0.5), f64::INFINITY, 0.01);
        assert!(hit < 0.0);
    }
}
