//! Shared by the benches: the maps they plan on.

use hybrid_dwa::suite::Rng;
use hybrid_dwa::world::{GridData, ObstacleShape};

/// A `w` x `h` costmap of `r` m cells from `origin`, with round posts of 0.15 m diameter about
/// every `spacing` m (jittered by a fixed seed), as a lidar-built costmap of a cluttered field holds.
pub fn costmap(origin: [f64; 2], w: usize, h: usize, r: f64, spacing: f64, seed: u64) -> ObstacleShape {
    let mut data = vec![0i8; w * h];
    let mut rng = Rng::new(seed);
    let (mut x, post) = (spacing / 2.0, 0.075);
    while x < w as f64 * r {
        let mut y = spacing / 2.0;
        while y < h as f64 * r {
            let (cx, cy) = (x + rng.range(-0.3, 0.3) * spacing, y + rng.range(-0.3, 0.3) * spacing);
            let (i0, i1) = (((cx - post) / r).floor().max(0.0) as usize, (((cx + post) / r).ceil() as usize).min(w));
            let (j0, j1) = (((cy - post) / r).floor().max(0.0) as usize, (((cy + post) / r).ceil() as usize).min(h));
            for j in j0..j1 {
                for i in i0..i1 {
                    if ((i as f64 + 0.5) * r - cx).hypot((j as f64 + 0.5) * r - cy) <= post + r / 2.0 {
                        data[j * w + i] = 100;
                    }
                }
            }
            y += spacing;
        }
        x += spacing;
    }
    ObstacleShape::OccupancyGrid {
        origin,
        resolution: r,
        width: w,
        height: h,
        data: GridData(data),
        occupied_threshold: 65,
        unknown: Default::default(),
    }
}
