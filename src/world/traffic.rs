//! Moving obstacles ("traffic"): shapes that move at a constant velocity, predicted exactly.
//!
//! Time `t` is in seconds on the clock of the request: t = 0 is the time of a plan request's state,
//! or the start of a simulated flight. Position at t is the shape at t = 0 moved by `velocity * t`
//! (world frame, metres, x north and y east).
//!
//! Why no field: the static map's clearance field is built once and cached; a moving obstacle is in a
//! new place every cycle, and there are few of them, so each is queried exactly. The one geometric
//! idea that keeps a moving obstacle as cheap as a static one: seen from the obstacle, a vehicle that
//! flies a straight segment from `a` at `ta` to `b` at `tb` also flies a straight segment, from
//! `a - v ta` to `b - v tb`. The smallest distance along it is then the static problem, refined by the
//! same Lipschitz bisection ([`super::segment_clearance`]).

use super::{Obstacle, segment_clearance};

/// One moving obstacle: its shape where it is at t = 0, and its velocity (m/s, [north, east]).
#[derive(Clone, Debug)]
pub struct Mover {
    pub obstacle: Obstacle,
    pub velocity: [f64; 2],
}

impl Mover {
    /// Signed distance (m) from `(x, y)` to this obstacle where it is at time `t`. Exact.
    #[inline]
    pub fn distance(&self, x: f64, y: f64, t: f64) -> f64 {
        self.obstacle.signed_distance(x - self.velocity[0] * t, y - self.velocity[1] * t)
    }

    /// [`distance`](Self::distance) where it is below `below`; elsewhere any value at or above
    /// `below`. A circle then costs a product instead of a square root: most moving obstacles are
    /// far from most points asked about.
    #[inline]
    pub fn distance_below(&self, x: f64, y: f64, t: f64, below: f64) -> f64 {
        let (x, y) = (x - self.velocity[0] * t, y - self.velocity[1] * t);
        match self.obstacle.circle() {
            Some((c, r)) => {
                let d2 = (x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]);
                let reach = below + r;
                if reach > 0.0 && d2 >= reach * reach { below } else { d2.sqrt() - r }
            }
            None => self.obstacle.signed_distance(x, y),
        }
    }

    /// Smallest signed distance (m) along the straight segment flown from `a` at `ta` to `b` at `tb`,
    /// a lower bound refined to within `tol` wherever it falls below `enough` (a circle's is exact).
    pub fn segment_clearance(&self, a: (f64, f64), ta: f64, b: (f64, f64), tb: f64, enough: f64, tol: f64) -> f64 {
        let [vn, ve] = self.velocity;
        let (ra, rb) = ((a.0 - vn * ta, a.1 - ve * ta), (b.0 - vn * tb, b.1 - ve * tb));
        if let Some((c, r)) = self.obstacle.circle() {
            // Seen from the circle the vehicle flies ra -> rb: the centre's distance to that segment.
            return closest_between(ra, rb, (c[0], c[1]), (c[0], c[1])).0 - r;
        }
        let d = |x: f64, y: f64| self.obstacle.signed_distance(x, y);
        segment_clearance(&d, ra, rb, d(ra.0, ra.1), d(rb.0, rb.1), enough, tol)
    }

    pub fn speed(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1])
    }
}

/// Another vehicle's announced path: its footprint (a circle of `radius`, m) at `points[k]` at time
/// `t_start + k dt`, moving straight and uniformly between them, at rest at the last one after it.
/// A fleet's vehicles announce the first period of their choice followed by the braking path that
/// made it admissible, so each can plan against where the others would be if all of them braked.
#[derive(Clone, Debug)]
pub struct Announced {
    pub t_start: f64,
    pub dt: f64,
    pub points: Vec<(f64, f64)>,
    pub radius: f64,
    /// Fastest speed along the path, m/s (every rollout asks: kept, not recounted).
    top_speed: f64,
}

impl Announced {
    pub fn new(t_start: f64, dt: f64, points: Vec<(f64, f64)>, radius: f64) -> Self {
        let top_speed = points.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) / dt).fold(0.0, f64::max);
        Announced { t_start, dt, points, radius, top_speed }
    }

    /// The same path on a clock whose t = 0 is `t_ref` on this one's.
    pub fn on_clock(&self, t_ref: f64) -> Announced {
        Announced { t_start: self.t_start - t_ref, ..self.clone() }
    }

    /// Index of the piece that holds time `t` (before the start: the first point, held).
    fn piece(&self, t: f64) -> Option<usize> {
        let u = (t - self.t_start) / self.dt;
        let k = if u <= 0.0 { 0 } else { u.floor() as usize };
        (u > 0.0 && k + 1 < self.points.len()).then_some(k)
    }

    /// Centre position at time `t`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        match self.piece(t) {
            Some(k) => {
                let s = (t - self.t_start) / self.dt - k as f64;
                let ((ax, ay), (bx, by)) = (self.points[k], self.points[k + 1]);
                (ax + s * (bx - ax), ay + s * (by - ay))
            }
            None if t <= self.t_start => self.points[0],
            None => *self.points.last().expect("a path has a point"),
        }
    }

    pub fn distance(&self, x: f64, y: f64, t: f64) -> f64 {
        let (cx, cy) = self.at(t);
        (x - cx).hypot(y - cy) - self.radius
    }

    /// Smallest distance (m) to this footprint along the straight segment flown from `a` at `ta`
    /// to `b` at `tb`: split at the path's own knots, each piece is two uniform motions, exact.
    pub fn segment_clearance(&self, a: (f64, f64), ta: f64, b: (f64, f64), tb: f64) -> f64 {
        let at_own = |t: f64| {
            let s = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
            (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1))
        };
        let mut best = f64::INFINITY;
        let mut t = ta;
        // Knots inside (ta, tb): a rollout step and a path piece share the fleet's clock, so
        // there are at most a few.
        let pieces = ((tb - ta) / self.dt).ceil().max(0.0) as usize + 2;
        for _ in 0..pieces {
            let mut knot = self.t_start + (((t - self.t_start) / self.dt).floor() + 1.0).max(0.0) * self.dt;
            if knot <= t + 1e-9 {
                knot += self.dt;
            }
            let end = knot.min(tb);
            let (d, _) = closest_between(at_own(t), at_own(end), self.at(t), self.at(end));
            best = best.min(d - self.radius);
            if end >= tb {
                break;
            }
            t = end;
        }
        best
    }

    /// Smallest distance (m) from the point `(x, y)` to this footprint anywhere along the path from
    /// time `t` on, to its rest point: where a vehicle at rest at `(x, y)` must not be.
    pub fn rest_clearance(&self, x: f64, y: f64, t: f64) -> f64 {
        let first = self.piece(t).unwrap_or(if t <= self.t_start { 0 } else { self.points.len() - 1 });
        let mut best = (x - self.at(t).0).hypot(y - self.at(t).1);
        for w in self.points[first..].windows(2) {
            let (d, _) = closest_between((x, y), (x, y), w[0], w[1]);
            best = best.min(d);
        }
        let last = *self.points.last().expect("a path has a point");
        best.min((x - last.0).hypot(y - last.1)) - self.radius
    }

    /// Speed (m/s) at time `t`: along the piece that holds it, 0 before the start and at rest.
    pub fn speed_at(&self, t: f64) -> f64 {
        self.piece(t).map_or(0.0, |k| {
            (self.points[k + 1].0 - self.points[k].0).hypot(self.points[k + 1].1 - self.points[k].1) / self.dt
        })
    }

    /// Fastest speed along the path, m/s.
    pub fn speed(&self) -> f64 {
        self.top_speed
    }
}

/// Smallest distance (m) between two points moving straight and uniformly over the same period,
/// from `a0` to `a1` and from `b0` to `b1`, and the fraction of the period where it falls: the
/// distance of the origin to the relative segment, exact.
pub fn closest_between(a0: (f64, f64), a1: (f64, f64), b0: (f64, f64), b1: (f64, f64)) -> (f64, f64) {
    let (px, py) = (a0.0 - b0.0, a0.1 - b0.1);
    let (dx, dy) = ((a1.0 - a0.0) - (b1.0 - b0.0), (a1.1 - a0.1) - (b1.1 - b0.1));
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 { (-(px * dx + py * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    ((px + s * dx).hypot(py + s * dy), s)
}

/// The moving obstacles of one request, and (in a fleet) the other vehicles' announced paths.
#[derive(Clone, Debug, Default)]
pub struct Traffic {
    pub movers: Vec<Mover>,
    pub announced: Vec<Announced>,
}

impl Traffic {
    pub fn new(movers: Vec<Mover>) -> Self {
        Traffic { movers, announced: Vec::new() }
    }

    pub fn is_empty(&self) -> bool {
        self.movers.is_empty() && self.announced.is_empty()
    }

    /// Distance (m) from `(x, y)` to the nearest moving obstacle at time `t`; infinite if there is none.
    #[inline]
    pub fn distance(&self, x: f64, y: f64, t: f64) -> f64 {
        let mut best = f64::INFINITY;
        for m in &self.movers {
            best = best.min(m.distance_below(x, y, t, best));
        }
        self.announced.iter().fold(best, |best, p| best.min(p.distance(x, y, t)))
    }

    /// The nearest moving obstacle (not announced path) to `(x, y)` at time `t`, if any.
    pub fn nearest(&self, x: f64, y: f64, t: f64) -> Option<&Mover> {
        self.movers.iter().min_by(|a, b| a.distance(x, y, t).total_cmp(&b.distance(x, y, t)))
    }

    /// Smallest distance (m) to any moving obstacle along the segment flown from `a` at `ta` to `b`
    /// at `tb` (see [`Mover::segment_clearance`]); infinite if there is none.
    pub fn segment_clearance(&self, a: (f64, f64), ta: f64, b: (f64, f64), tb: f64, enough: f64, tol: f64) -> f64 {
        let paths = self.announced.iter().map(|p| p.segment_clearance(a, ta, b, tb));
        self.movers
            .iter()
            .map(|m| m.segment_clearance(a, ta, b, tb, enough, tol))
            .chain(paths)
            .fold(f64::INFINITY, f64::min)
    }

    /// Smallest distance (m) from `(x, y)` to the rest of every announced path from time `t` on
    /// ([`Announced::rest_clearance`]); infinite if there is none. Moving obstacles do not count:
    /// what one does to a vehicle at rest is beyond braking.
    pub fn rest_clearance(&self, x: f64, y: f64, t: f64) -> f64 {
        self.announced.iter().map(|p| p.rest_clearance(x, y, t)).fold(f64::INFINITY, f64::min)
    }

    /// The fastest obstacle's speed, m/s (0 with none).
    pub fn top_speed(&self) -> f64 {
        self.movers.iter().map(Mover::speed).chain(self.announced.iter().map(Announced::speed)).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::ObstacleShape;

    /// The smallest distance along a flown segment by brute force: `n` samples, each against the
    /// traffic where it is at that sample's time.
    fn sampled_minimum(traffic: &Traffic, a: (f64, f64), ta: f64, b: (f64, f64), tb: f64, n: usize) -> f64 {
        (0..=n)
            .map(|i| {
                let s = i as f64 / n as f64;
                traffic.distance(a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1), ta + s * (tb - ta))
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn mover(shape: ObstacleShape, velocity: [f64; 2]) -> Mover {
        Mover { obstacle: Obstacle::new(shape).unwrap(), velocity }
    }

    #[test]
    fn segment_clearance_in_the_obstacles_frame_matches_dense_sampling() {
        let traffic = Traffic::new(vec![
            mover(ObstacleShape::Circle { center: [50.0, -30.0], radius: 2.0 }, [0.0, 10.0]),
            mover(ObstacleShape::Rectangle { center: [80.0, 40.0], size: [6.0, 3.0], rotation: 0.4 }, [-8.0, -6.0]),
            mover(
                ObstacleShape::Polygon {
                    holes: Vec::new(),
                    vertices: vec![[20.0, 20.0], [26.0, 20.0], [26.0, 30.0], [23.0, 24.0], [20.0, 30.0]],
                },
                [3.0, -4.0],
            ),
        ]);
        // Straight segments flown at various times; the exact answer by sampling the segment finely
        // with the obstacles placed at each sample's time.
        let mut worst: f64 = 0.0;
        for k in 0..400 {
            let f = |s: f64| (k as f64 * s) % 1.0;
            let a = (100.0 * f(0.618_034), -50.0 + 100.0 * f(0.414_214));
            let b = (a.0 + 30.0 * (f(0.732_051) - 0.5), a.1 + 30.0 * (f(0.236_068) - 0.5));
            let (ta, tb) = (5.0 * f(0.302_776), 5.0 * f(0.302_776) + 0.2 + f(0.561_553));
            let sampled = sampled_minimum(&traffic, a, ta, b, tb, 2000);
            let bound = traffic.segment_clearance(a, ta, b, tb, f64::INFINITY, 0.01);
            // Below zero the search stops at the first contact it proves: only the sign is meant.
            if sampled > 0.0 {
                assert!(bound <= sampled + 1e-9, "segment {k}: bound {bound} above the sampled minimum {sampled}");
                worst = worst.max(sampled - bound);
            } else {
                assert!(bound <= 0.0, "segment {k}: a contact (sampled {sampled}) not found: {bound}");
            }
        }
        assert!(worst < 0.05, "refined to within the tolerance (plus sampling): {worst}");
    }

    #[test]
    fn distance_below_is_exact_below_its_bound_and_not_under_it_above() {
        let m = mover(ObstacleShape::Circle { center: [30.0, 0.0], radius: 2.0 }, [-5.0, 0.0]);
        // At t = 2 s the circle is centred at (20, 0): 18 m from the origin.
        assert!((m.distance(0.0, 0.0, 2.0) - 18.0).abs() < 1e-12);
        for below in [f64::INFINITY, 30.0, 18.5] {
            assert_eq!(m.distance_below(0.0, 0.0, 2.0, below), m.distance(0.0, 0.0, 2.0), "below {below}");
        }
        for below in [18.0, 10.0, -1.0, -3.0] {
            assert!(m.distance_below(0.0, 0.0, 2.0, below) >= below, "below {below}");
        }
        // Inside the circle, a bound above the (negative) distance gets the distance.
        assert!((m.distance_below(20.5, 0.0, 2.0, 0.0) + 1.5).abs() < 1e-12);
    }

    #[test]
    fn an_announced_path_is_measured_exactly_piece_by_piece() {
        // North 10 m per 1 s piece for two pieces, then at rest at (20, 0).
        let path = Announced::new(1.0, 1.0, vec![(0.0, 0.0), (10.0, 0.0), (20.0, 0.0)], 1.0);
        assert_eq!(path.at(0.0), (0.0, 0.0));
        assert_eq!(path.at(1.5), (5.0, 0.0));
        assert_eq!(path.at(9.0), (20.0, 0.0));
        assert!((path.speed() - 10.0).abs() < 1e-12);
        let traffic = Traffic { movers: Vec::new(), announced: vec![path] };
        // Segments straddling knots, against dense sampling.
        for k in 0..200 {
            let f = |m: f64| ((k as f64 + 1.0) * m) % 1.0;
            let (a, b) = ((30.0 * f(0.61) - 5.0, 10.0 * f(0.41) - 5.0), (30.0 * f(0.73) - 5.0, 10.0 * f(0.23) - 5.0));
            let (ta, tb) = (4.0 * f(0.31), 4.0 * f(0.31) + 0.1 + 1.5 * f(0.83));
            let sampled = sampled_minimum(&traffic, a, ta, b, tb, 4000);
            let exact = traffic.segment_clearance(a, ta, b, tb, f64::INFINITY, 0.01);
            assert!(exact <= sampled + 1e-9 && sampled - exact < 0.02, "segment {k}: {exact} vs sampled {sampled}");
        }
    }

    #[test]
    fn closest_between_two_straight_motions() {
        let (d, s) = closest_between((-10.0, 0.0), (10.0, 0.0), (10.0, 1.0), (-10.0, 1.0));
        assert!((d - 1.0).abs() < 1e-12 && (s - 0.5).abs() < 1e-12, "head-on, 1 m aside: {d} at {s}");
        let (d, _) = closest_between((0.0, 3.0), (0.0, 3.0), (-5.0, 0.0), (5.0, 0.0));
        assert!((d - 3.0).abs() < 1e-12, "one standing still");
        let (d, _) = closest_between((0.0, 0.0), (4.0, 0.0), (0.0, 2.0), (4.0, 2.0));
        assert!((d - 2.0).abs() < 1e-12, "side by side at one velocity");
    }

    #[test]
    fn a_crossing_obstacle_is_where_its_velocity_puts_it() {
        let traffic =
            Traffic::new(vec![mover(ObstacleShape::Circle { center: [0.0, 20.0], radius: 1.0 }, [0.0, -10.0])]);
        assert!((traffic.distance(0.0, 0.0, 0.0) - 19.0).abs() < 1e-12);
        assert!((traffic.distance(0.0, 0.0, 2.0) + 1.0).abs() < 1e-12, "at t = 2 s it covers the origin");
        // Flying north through the origin 1 s too late to meet it, and just in time.
        assert!(traffic.segment_clearance((-10.0, 0.0), 0.0, (10.0, 0.0), 1.0, f64::INFINITY, 0.01) > 5.0);
        assert!(traffic.segment_clearance((-10.0, 0.0), 1.0, (10.0, 0.0), 3.0, f64::INFINITY, 0.01) < 0.0);
        assert_eq!(Traffic::default().distance(0.0, 0.0, 0.0), f64::INFINITY);
    }
}
