//! Where a ray first meets an obstacle: sphere tracing on the exact distance (Hart, 1996). From a
//! point whose nearest obstacle is d away, the ray can advance d without touching anything, so it
//! does, until the distance falls below a tolerance (a return) or the ray passes its range.

use super::World;

/// A return closer than this to the surface counts as on it, m.
const SURFACE: f64 = 1e-3;
/// Steps one ray may take: a ray grazing a surface advances slowly; past this it is no return.
const MAX_STEPS: usize = 400;

/// The first obstacle point (not the bounds: a fence is not seen) on the ray from `origin` along
/// the world angle `angle` (rad, clockwise from north like heading), within `range` m.
pub fn first_hit(world: &World, origin: [f64; 2], angle: f64, range: f64) -> Option<[f64; 2]> {
    let (ux, uy) = (angle.cos(), angle.sin());
    let mut s = 0.0;
    for _ in 0..MAX_STEPS {
        let (x, y) = (origin[0] + s * ux, origin[1] + s * uy);
        let d = world.obstacle_distance(x, y);
        if d < SURFACE {
            return Some([x, y]);
        }
        s += d;
        if s >= range {
            return None;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Obstacle, ObstacleShape};

    #[test]
    fn rays_stop_on_the_nearest_surface_and_miss_past_their_range() {
        let world = World::new(
            vec![
                Obstacle::new(ObstacleShape::Circle { center: [10.0, 0.0], radius: 2.0 }).unwrap(),
                Obstacle::new(ObstacleShape::Rectangle { center: [0.0, 20.0], size: [4.0, 2.0], rotation: 0.0 })
                    .unwrap(),
            ],
            None,
        );
        let hit = first_hit(&world, [0.0, 0.0], 0.0, 30.0).unwrap();
        assert!((hit[0] - 8.0).abs() < 2e-3 && hit[1].abs() < 1e-9, "{hit:?}");
        // East (+90 degrees, clockwise from north): the rectangle's face at y = 19.
        let hit = first_hit(&world, [0.0, 0.0], std::f64::consts::FRAC_PI_2, 30.0).unwrap();
        assert!((hit[1] - 19.0).abs() < 2e-3, "{hit:?}");
        assert!(first_hit(&world, [0.0, 0.0], 0.0, 7.0).is_none());
        assert!(first_hit(&world, [0.0, 0.0], std::f64::consts::PI, 1000.0).is_none());
    }
}
