//! WGS84 latitude and longitude against the service's local frame: the plane tangent to the
//! ellipsoid at an origin, x north and y east (m), the frame every planner quantity is in.
//!
//! A geodetic point (latitude, longitude in degrees, ellipsoidal height in m) goes to
//! earth-centred earth-fixed (ECEF) coordinates and from there, rotated about the origin, to
//! north-east-down (NED): exact, no flat-earth series. The service plans in two dimensions at the
//! origin's height, so a latitude and longitude stand for the point at that height, and a local
//! `[x, y]` for the point at that height whose NED north and east they are (found by iterating the
//! down coordinate, to a micrometre).
//!
//! What the plane does not keep: within `r` of the origin the tangent plane lies above the curved
//! ellipsoid by about r^2 / 2R (7.8 m at 10 km, dropped with the down coordinate), and a distance
//! measured in it from the origin is shorter than on the ground by about r^3 / 6R^2 (4 mm at
//! 10 km, 0.5 m at 50 km). Conversions both ways agree to well under a millimetre.

use serde::{Deserialize, Serialize};

/// WGS84 semi-major axis, m, and flattening.
pub const A: f64 = 6_378_137.0;
pub const F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared.
const E2: f64 = F * (2.0 - F);

/// A local frame's origin on the WGS84 ellipsoid: degrees north and east, and the ellipsoidal
/// height the service plans at (m; 0 by default).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    pub lat: f64,
    pub lon: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub alt: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// ECEF coordinates (m) of a geodetic point, angles in degrees.
pub fn geodetic_to_ecef(lat: f64, lon: f64, h: f64) -> [f64; 3] {
    let (sl, cl) = lat.to_radians().sin_cos();
    let (so, co) = lon.to_radians().sin_cos();
    let n = A / (1.0 - E2 * sl * sl).sqrt();
    [(n + h) * cl * co, (n + h) * cl * so, (n * (1.0 - E2) + h) * sl]
}

/// Geodetic latitude, longitude (degrees) and height (m) of an ECEF point. The latitude is
/// iterated (each pass shrinks its error by about the eccentricity squared, 1/150) until it stops
/// changing; near the poles the height is read off the z axis, where cos(lat) vanishes.
pub fn ecef_to_geodetic(p: [f64; 3]) -> (f64, f64, f64) {
    let [x, y, z] = p;
    let r = x.hypot(y);
    let lon = y.atan2(x);
    let mut lat = z.atan2(r * (1.0 - E2));
    let mut h = 0.0;
    for _ in 0..20 {
        let (sl, cl) = lat.sin_cos();
        let n = A / (1.0 - E2 * sl * sl).sqrt();
        h = if cl.abs() > 0.5 { r / cl - n } else { z / sl - n * (1.0 - E2) };
        let next = z.atan2(r * (1.0 - E2 * n / (n + h)));
        if (next - lat).abs() < 1e-15 {
            lat = next;
            break;
        }
        lat = next;
    }
    (lat.to_degrees(), lon.to_degrees(), h)
}

/// The tangent frame at an origin: ECEF to NED and back.
#[derive(Clone, Copy, Debug)]
pub struct Tangent {
    pub origin: Origin,
    centre: [f64; 3],
    /// Rows: the north, east and down unit vectors at the origin, in ECEF.
    axes: [[f64; 3]; 3],
}

impl Tangent {
    pub fn new(origin: Origin) -> Tangent {
        let (sl, cl) = origin.lat.to_radians().sin_cos();
        let (so, co) = origin.lon.to_radians().sin_cos();
        let axes = [[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]];
        Tangent { origin, centre: geodetic_to_ecef(origin.lat, origin.lon, origin.alt), axes }
    }

    /// North, east, down (m) of a geodetic point (degrees, m).
    pub fn ned(&self, lat: f64, lon: f64, h: f64) -> [f64; 3] {
        let p = geodetic_to_ecef(lat, lon, h);
        let d = [p[0] - self.centre[0], p[1] - self.centre[1], p[2] - self.centre[2]];
        self.axes.map(|u| u[0] * d[0] + u[1] * d[1] + u[2] * d[2])
    }

    /// Geodetic latitude, longitude (degrees) and height (m) of a point given in NED.
    pub fn geodetic(&self, ned: [f64; 3]) -> (f64, f64, f64) {
        let mut p = self.centre;
        for (k, u) in self.axes.iter().enumerate() {
            for (pi, ui) in p.iter_mut().zip(u) {
                *pi += ned[k] * ui;
            }
        }
        ecef_to_geodetic(p)
    }

    /// The local `[x, y]` (m, north and east) of a latitude and longitude at the origin's height.
    pub fn local(&self, lat: f64, lon: f64) -> [f64; 2] {
        let [n, e, _] = self.ned(lat, lon, self.origin.alt);
        [n, e]
    }

    /// The latitude and longitude (degrees) at the origin's height whose local position is `p`:
    /// the inverse of [`local`](Self::local). The point straight below `p` in the plane is found by
    /// stepping the down coordinate by the height still wrong; within 100 km the local vertical
    /// tilts by under a degree, and four passes meet the micrometre.
    pub fn lat_lon(&self, p: [f64; 2]) -> (f64, f64) {
        let mut down = 0.5 * (p[0] * p[0] + p[1] * p[1]) / A;
        let (mut lat, mut lon) = (self.origin.lat, self.origin.lon);
        for _ in 0..8 {
            let (la, lo, h) = self.geodetic([p[0], p[1], down]);
            (lat, lon) = (la, lo);
            let off = h - self.origin.alt;
            if off.abs() < 1e-6 {
                break;
            }
            down += off;
        }
        (lat, lon)
    }
}

/// From one local frame to another: a point of the plane at one origin to the point of the
/// plane at another with the same latitude and longitude, and a heading to the same bearing.
/// Between origins a few kilometres apart this is a shift and a turn by the meridians' convergence
/// (about 0.01 degrees per kilometre east at mid latitudes), but it is computed exactly, through
/// latitude and longitude.
#[derive(Clone, Copy, Debug)]
pub struct Reframe {
    from: Tangent,
    to: Tangent,
}

impl Reframe {
    /// The map from the frame at `from` to the frame at `to`; `None` when there is nothing to map:
    /// either frame unknown (taken to be the same), or the same origin.
    pub fn between(from: Option<Origin>, to: Option<Origin>) -> Option<Reframe> {
        match (from, to) {
            (Some(f), Some(t)) if f != t => Some(Reframe { from: Tangent::new(f), to: Tangent::new(t) }),
            _ => None,
        }
    }

    pub fn point(&self, p: [f64; 2]) -> [f64; 2] {
        let (lat, lon) = self.from.lat_lon(p);
        self.to.local(lat, lon)
    }

    /// A position and heading (rad, 0 north, pi/2 east), the heading by a point 100 m ahead.
    pub fn pose(&self, p: [f64; 2], heading: f64) -> ([f64; 2], f64) {
        let (q, ahead) = (self.point(p), self.point([p[0] + 100.0 * heading.cos(), p[1] + 100.0 * heading.sin()]));
        (q, (ahead[1] - q[1]).atan2(ahead[0] - q[0]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MATLAB's geodetic2ned example (Mapping Toolbox, WGS84): Mount Mansfield from an aircraft,
    /// published to the decimetre and the centimetre.
    #[test]
    fn matches_matlabs_mount_mansfield() {
        let t = Tangent::new(Origin { lat: 44.532, lon: -72.782, alt: 1699.0 });
        let [n, e, d] = t.ned(44.544, -72.814, 1340.0);
        assert!((n - 1334.3).abs() < 0.05, "north {n}");
        assert!((e - -2543.6).abs() < 0.05, "east {e}");
        assert!((d - 359.65).abs() < 0.005, "down {d}");
    }

    /// MATLAB's geodetic2enu example: the Matterhorn from Zermatt, to the decimetre.
    #[test]
    fn matches_matlabs_matterhorn() {
        let t = Tangent::new(Origin { lat: 46.017, lon: 7.750, alt: 1673.0 });
        let [n, e, d] = t.ned(45.976, 7.658, 4531.0);
        assert!((e - -7134.8).abs() < 0.05, "east {e}");
        assert!((n - -4556.3).abs() < 0.05, "north {n}");
        assert!((-d - 2852.4).abs() < 0.05, "up {}", -d);
    }

    /// pymap3d 3.2.0's geodetic2ned (an independent implementation) on the same ellipsoid, for
    /// points from 1 to 90 km away at five origins, to the millimetre.
    #[test]
    fn matches_pymap3d() {
        for (origin, point, want) in REFERENCE {
            let t = Tangent::new(Origin { lat: origin[0], lon: origin[1], alt: origin[2] });
            let got = t.ned(point[0], point[1], point[2]);
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-3, "{origin:?} -> {point:?}: {got:?} against {want:?}");
            }
        }
    }

    /// Each geodetic point back from its NED, and each plane point back from its latitude and
    /// longitude, to a micrometre, up to 100 km out and near a pole.
    #[test]
    fn round_trips() {
        for origin in [[0.0, 0.0], [51.4779, -0.0015], [-33.86, 151.21], [89.5, 20.0], [-70.0, -179.99]] {
            let t = Tangent::new(Origin { lat: origin[0], lon: origin[1], alt: 120.0 });
            for p in [[0.0, 0.0], [10.0, -3.0], [9_000.0, 4_000.0], [-70_000.0, 70_000.0], [0.0, -100_000.0]] {
                let (lat, lon) = t.lat_lon(p);
                let back = t.local(lat, lon);
                assert!((back[0] - p[0]).abs() < 1e-6 && (back[1] - p[1]).abs() < 1e-6, "{origin:?} {p:?} -> {back:?}");
                let (la, lo, h) = t.geodetic(t.ned(lat, lon, 500.0));
                assert!((la - lat).abs() < 1e-11 && (lo - lon).abs() < 1e-11 && (h - 500.0).abs() < 1e-6);
            }
        }
    }

    /// The bound the module states: 10 km out along a meridian, the plane's north falls short of
    /// the ground's arc length by under 5 mm.
    #[test]
    fn the_plane_keeps_distances_within_10_km() {
        let t = Tangent::new(Origin { lat: 45.0, lon: 10.0, alt: 0.0 });
        // Meridian arc from 45 deg to 45 deg + dlat by the radius of curvature in the meridian,
        // M = a (1 - e^2) / (1 - e^2 sin^2)^1.5, integrated with Simpson's rule.
        let m = |lat: f64| A * (1.0 - E2) / (1.0 - E2 * lat.to_radians().sin().powi(2)).powf(1.5);
        let dlat = 10_000.0 / m(45.0);
        let (a, b) = (45.0_f64, 45.0 + dlat.to_degrees());
        let arc = (b - a).to_radians() / 6.0 * (m(a) + 4.0 * m(0.5 * (a + b)) + m(b));
        let [n, _] = t.local(b, 10.0);
        assert!(arc - n > 0.0 && arc - n < 5e-3, "arc {arc} plane {n}");
    }

    /// A point moved to another frame has the same latitude and longitude there, and a heading
    /// keeps its bearing: the frames 2 km apart at 47 degrees north differ by a turn of about
    /// 0.02 degrees.
    #[test]
    fn a_reframed_point_is_the_same_place() {
        let (a, b) = (Origin { lat: 47.3977, lon: 8.5456, alt: 0.0 }, Origin { lat: 47.3905, lon: 8.5207, alt: 430.0 });
        assert!(Reframe::between(Some(a), Some(a)).is_none() && Reframe::between(Some(a), None).is_none());
        let r = Reframe::between(Some(a), Some(b)).unwrap();
        let (ta, tb) = (Tangent::new(a), Tangent::new(b));
        for p in [[0.0, 0.0], [250.0, -80.0], [-3_000.0, 1_500.0]] {
            let q = r.point(p);
            let ((la, lo), (lb, lob)) = (ta.lat_lon(p), tb.lat_lon(q));
            assert!((la - lb).abs() < 1e-11 && (lo - lob).abs() < 1e-11, "{p:?} -> {q:?}");
            let back = Reframe::between(Some(b), Some(a)).unwrap().point(q);
            assert!((back[0] - p[0]).abs() < 1e-6 && (back[1] - p[1]).abs() < 1e-6);
        }
        // The origin of `a` lies about 800 m north and 1.9 km east of `b`'s.
        let q = r.point([0.0, 0.0]);
        assert!((q[0] - 800.0).abs() < 20.0 && (q[1] - 1_876.0).abs() < 20.0, "{q:?}");
        // Due north at `a`, east of `b`, points toward the pole: in `b`'s plane that is north turned
        // west by the meridians' convergence, (lon_a - lon_b) sin(lat).
        let (_, h) = r.pose([0.0, 0.0], 0.0);
        let convergence = (a.lon - b.lon).to_radians() * 47.394f64.to_radians().sin();
        assert!((h + convergence).abs() < 2e-6 && h.abs() > 1e-4, "heading {h}, convergence {convergence}");
    }

    /// From pymap3d 3.2.0: `pymap3d.geodetic2ned(lat, lon, h, lat0, lon0, h0)` (WGS84).
    const REFERENCE: [([f64; 3], [f64; 3], [f64; 3]); 5] = [
        ([0.0, 0.0, 0.0], [0.009, 0.0, 0.0], [995.1685, 0.0000, 0.0782]),
        ([47.397742, 8.545594, 488.0], [47.4, 8.6, 520.0], [252.4972, 4107.2531, -30.6751]),
        ([-33.8568, 151.2153, 40.0], [-34.2, 150.9, 0.0], [-38113.0590, -29060.3315, 220.4174]),
        ([64.1466, -21.9426, 10.0], [64.9, -21.0, 300.0], [84325.0142, 44633.9035, 422.3583]),
        ([78.22, 15.65, 0.0], [78.9, 16.5, 0.0], [76052.6254, 18275.0601, 478.2019]),
    ];
}
