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

    /// Smallest signed distance (m) along the straight segment flown from `a` at `ta` to `b` at `tb`,
    /// a lower bound refined to within `tol` wherever it falls below `enough`.
    pub fn segment_clearance(&self, a: (f64, f64), ta: f64, b: (f64, f64), tb: f64, enough: f64, tol: f64) -> f64 {
        let [vn, ve] = self.velocity;
        let (ra, rb) = ((a.0 - vn * ta, a.1 - ve * ta), (b.0 - vn * tb, b.1 - ve * tb));
        let d = |x: f64, y: f64| self.obstacle.signed_distance(x, y);
        segment_clearance(&d, ra, rb, d(ra.0, ra.1), d(rb.0, rb.1), enough, tol)
    }

    pub fn speed(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1])
    }
}

/// The moving obstacles of one request.
#[derive(Clone, Debug, Default)]
pub struct Traffic {
    pub movers: Vec<Mover>,
}

impl Traffic {
    pub fn new(movers: Vec<Mover>) -> Self {
        Traffic { movers }
    }

    pub fn is_empty(&self) -> bool {
        self.movers.is_empty()
    }

    /// Distance (m) from `(x, y)` to the nearest moving obstacle at time `t`; infinite if there is none.
    #[inline]
    pub fn distance(&self, x: f64, y: f64, t: f64) -> f64 {
        self.movers.iter().map(|m| m.distance(x, y, t)).fold(f64::INFINITY, f64::min)
    }

    /// The nearest moving obstacle to `(x, y)` at time `t`, if any.
    pub fn nearest(&self, x: f64, y: f64, t: f64) -> Option<&Mover> {
        self.movers.iter().min_by(|a, b| a.distance(x, y, t).total_cmp(&b.distance(x, y, t)))
    }

    /// Smallest distance (m) to any moving obstacle along the segment flown from `a` at `ta` to `b`
    /// at `tb` (see [`Mover::segment_clearance`]); infinite if there is none.
    pub fn segment_clearance(&self, a: (f64, f64), ta: f64, b: (f64, f64), tb: f64, enough: f64, tol: f64) -> f64 {
        self.movers.iter().map(|m| m.segment_clearance(a, ta, b, tb, enough, tol)).fold(f64::INFINITY, f64::min)
    }

    /// The fastest obstacle's speed, m/s (0 with none).
    pub fn top_speed(&self) -> f64 {
        self.movers.iter().map(Mover::speed).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::ObstacleShape;

    fn mover(shape: ObstacleShape, velocity: [f64; 2]) -> Mover {
        Mover { obstacle: Obstacle::new(shape).unwrap(), velocity }
    }

    #[test]
    fn segment_clearance_in_the_obstacles_frame_matches_dense_sampling() {
        let traffic = Traffic::new(vec![
            mover(ObstacleShape::Circle { center: [50.0, -30.0], radius: 2.0 }, [0.0, 10.0]),
            mover(ObstacleShape::Rectangle { center: [80.0, 40.0], size: [6.0, 3.0], rotation: 0.4 }, [-8.0, -6.0]),
            mover(ObstacleShape::Polygon { vertices: vec![[20.0, 20.0], [26.0, 20.0], [26.0, 30.0], [23.0, 24.0], [20.0, 30.0]] }, [3.0, -4.0]),
        ]);
        // Straight segments flown at various times; the exact answer by sampling the segment finely
        // with the obstacles placed at each sample's time.
        let mut worst: f64 = 0.0;
        for k in 0..400 {
            let f = |s: f64| (k as f64 * s) % 1.0;
            let a = (100.0 * f(0.618_034), -50.0 + 100.0 * f(0.414_214));
            let b = (a.0 + 30.0 * (f(0.732_051) - 0.5), a.1 + 30.0 * (f(0.236_068) - 0.5));
            let (ta, tb) = (5.0 * f(0.302_776), 5.0 * f(0.302_776) + 0.2 + f(0.561_553));
            let sampled = (0..=2000)
                .map(|i| {
                    let s = i as f64 / 2000.0;
                    traffic.distance(a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1), ta + s * (tb - ta))
                })
                .fold(f64::INFINITY, f64::min);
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
    fn a_crossing_obstacle_is_where_its_velocity_puts_it() {
        let traffic = Traffic::new(vec![mover(ObstacleShape::Circle { center: [0.0, 20.0], radius: 1.0 }, [0.0, -10.0])]);
        assert!((traffic.distance(0.0, 0.0, 0.0) - 19.0).abs() < 1e-12);
        assert!((traffic.distance(0.0, 0.0, 2.0) + 1.0).abs() < 1e-12, "at t = 2 s it covers the origin");
        // Flying north through the origin 1 s too late to meet it, and just in time.
        assert!(traffic.segment_clearance((-10.0, 0.0), 0.0, (10.0, 0.0), 1.0, f64::INFINITY, 0.01) > 5.0);
        assert!(traffic.segment_clearance((-10.0, 0.0), 1.0, (10.0, 0.0), 3.0, f64::INFINITY, 0.01) < 0.0);
        assert_eq!(Traffic::default().distance(0.0, 0.0, 0.0), f64::INFINITY);
    }
}
