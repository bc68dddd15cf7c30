//! A set of points as an obstacle (a scan's returns, a depth camera's cloud projected down): each
//! point has no size, the footprint keeps the clearance. Distances are exact: points are binned in
//! square buckets, searched ring by ring outward from the query.

use super::Bounds;

#[derive(Clone, Debug)]
pub struct Points {
    /// Bucket (bx, by) of side `side` m holds `points[start[b]..start[b + 1]]`, b = by * nbx + bx.
    points: Vec<[f64; 2]>,
    start: Vec<u32>,
    origin: [f64; 2],
    side: f64,
    nbx: usize,
    nby: usize,
    aabb: Option<Bounds>,
}

/// Points per bucket on average, when they are spread evenly over their box.
const PER_BUCKET: f64 = 2.0;

impl Points {
    pub fn new(points: Vec<[f64; 2]>) -> Self {
        let aabb = Bounds::around(&points);
        let Some(b) = aabb else {
            return Points { points, start: vec![0, 0], origin: [0.0, 0.0], side: 1.0, nbx: 1, nby: 1, aabb };
        };
        let (w, h) = (b.max[0] - b.min[0], b.max[1] - b.min[1]);
        // Square buckets holding about PER_BUCKET points each, no thinner than the box allows.
        let side =
            (w * h * PER_BUCKET / points.len() as f64).sqrt().max(w.max(h) / (points.len() as f64 + 1.0)).max(1e-6);
        let nbx = ((w / side) as usize + 1).min(points.len() + 1);
        let nby = ((h / side) as usize + 1).min(points.len() + 1);
        let side = side.max(w / nbx as f64).max(h / nby as f64) * (1.0 + 1e-9);
        let bucket = |p: &[f64; 2]| {
            let bx = (((p[0] - b.min[0]) / side) as usize).min(nbx - 1);
            let by = (((p[1] - b.min[1]) / side) as usize).min(nby - 1);
            by * nbx + bx
        };
        let mut start = vec![0u32; nbx * nby + 1];
        for p in &points {
            start[bucket(p) + 1] += 1;
        }
        for k in 1..start.len() {
            start[k] += start[k - 1];
        }
        let mut fill = start.clone();
        let mut sorted = vec![[0.0; 2]; points.len()];
        for p in &points {
            let k = bucket(p);
            sorted[fill[k] as usize] = *p;
            fill[k] += 1;
        }
        Points { points: sorted, start, origin: b.min, side, nbx, nby, aabb }
    }

    pub fn aabb(&self) -> Option<Bounds> {
        self.aabb
    }

    pub fn iter(&self) -> impl Iterator<Item = &[f64; 2]> {
        self.points.iter()
    }

    /// The points inside box `b` (and a few near it: whole buckets are walked).
    pub fn within(&self, b: &Bounds) -> impl Iterator<Item = &[f64; 2]> + '_ {
        let clamp = |g: f64, n: usize| (g.floor().max(0.0) as usize).min(n.max(1) - 1);
        let (bx0, by0) = (
            clamp((b.min[0] - self.origin[0]) / self.side, self.nbx),
            clamp((b.min[1] - self.origin[1]) / self.side, self.nby),
        );
        let (bx1, by1) = (
            clamp((b.max[0] - self.origin[0]) / self.side, self.nbx),
            clamp((b.max[1] - self.origin[1]) / self.side, self.nby),
        );
        let empty = self.points.is_empty();
        (by0..=by1)
            .flat_map(move |by| (bx0..=bx1).map(move |bx| by * self.nbx + bx))
            .filter(move |_| !empty)
            .flat_map(move |k| &self.points[self.start[k] as usize..self.start[k + 1] as usize])
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Distance (m) from `(x, y)` to the nearest point; infinite if there is none. Every bucket of
    /// ring k around the query's (clamped) bucket is at least (k - 1) sides away.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        if self.points.is_empty() {
            return f64::INFINITY;
        }
        let clamp = |g: f64, n: usize| (g.floor().max(0.0) as usize).min(n - 1) as i64;
        let cx = clamp((x - self.origin[0]) / self.side, self.nbx);
        let cy = clamp((y - self.origin[1]) / self.side, self.nby);
        let last = cx.max(self.nbx as i64 - 1 - cx).max(cy).max(self.nby as i64 - 1 - cy);
        let mut best2 = f64::INFINITY;
        for k in 0..=last {
            let reach = (k - 1).max(0) as f64 * self.side;
            if reach * reach >= best2 {
                break;
            }
            for (bx, by) in super::ring((cx, cy), k) {
                if bx < 0 || by < 0 || bx >= self.nbx as i64 || by >= self.nby as i64 {
                    continue;
                }
                let b = by as usize * self.nbx + bx as usize;
                for p in &self.points[self.start[b] as usize..self.start[b + 1] as usize] {
                    best2 = best2.min((p[0] - x).powi(2) + (p[1] - y).powi(2));
                }
            }
        }
        best2.sqrt()
    }
}

/// The returns of a range scan as world points: ray k points at `heading + angle_min + k *
/// angle_increment` (clockwise from north, like heading) from `origin`; a range counts when it lies
/// in [range_min, range_max) (sensor_msgs/LaserScan's rule), `None` is no return.
pub fn scan_returns(
    origin: [f64; 2],
    heading: f64,
    angle_min: f64,
    angle_increment: f64,
    ranges: &[Option<f64>],
    range_min: f64,
    range_max: f64,
) -> Vec<[f64; 2]> {
    ranges
        .iter()
        .enumerate()
        .filter_map(|(k, r)| {
            let r = (*r)?;
            (r.is_finite() && r >= range_min && r < range_max).then(|| {
                let a = heading + angle_min + k as f64 * angle_increment;
                [origin[0] + r * a.cos(), origin[1] + r * a.sin()]
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_search_equals_brute_force() {
        for n in [1, 2, 7, 500] {
            let pts: Vec<[f64; 2]> =
                (0..n).map(|k| [((k * 37) % 101) as f64 * 0.3 - 10.0, ((k * 53) % 89) as f64 * 0.07]).collect();
            let set = Points::new(pts.clone());
            for k in 0..500 {
                let x = -20.0 + 40.0 * ((k as f64 * 0.618_033_988_75) % 1.0);
                let y = -10.0 + 25.0 * ((k as f64 * 0.414_213_562_37) % 1.0);
                let brute = pts.iter().map(|p| (p[0] - x).hypot(p[1] - y)).fold(f64::INFINITY, f64::min);
                assert!((set.distance(x, y) - brute).abs() < 1e-9, "n {n} at ({x}, {y})");
            }
        }
        assert!(Points::new(vec![]).distance(0.0, 0.0).is_infinite());
    }

    #[test]
    fn a_scan_measures_like_heading_and_drops_what_is_out_of_range() {
        let q = std::f64::consts::FRAC_PI_2;
        // Sensor at (1, 2) facing east; rays at -90, 0, +90 degrees from it: north, east, south.
        let p = scan_returns([1.0, 2.0], q, -q, q, &[Some(3.0), Some(10.0), None], 0.1, 10.0);
        assert_eq!(p.len(), 1);
        assert!((p[0][0] - 4.0).abs() < 1e-12 && (p[0][1] - 2.0).abs() < 1e-12, "{p:?}");
        let p = scan_returns([0.0, 0.0], q, 0.0, 0.0, &[Some(0.05), Some(2.0)], 0.1, 10.0);
        assert!(p.len() == 1 && (p[0][1] - 2.0).abs() < 1e-12);
    }
}
