//! Reaching a point through a turn circle (the point form of Dubins' shortest paths): a vehicle at
//! speed `s` that turns at rate `omega` flies an arc of radius s / omega, then a straight line. When
//! the target lies inside the circle on its side, turning toward it only orbits it: the vehicle has
//! to turn the long way round, or slow down first so that the circle shrinks. The arrival term uses
//! this near the target, where the path length alone made an orbit look one turn away forever.
//!
//! Frame: the target's offset in the body frame, `ahead` along the heading and `side` across it (m);
//! the mirror image is the same problem, so only |side| matters.

/// Length (m) of the shortest arc-then-line path from the origin, heading along +ahead, to within
/// `tolerance` m of the point (`ahead`, `side`), on a circle of radius `radius`; `(arc, line)`.
pub fn arc_then_line(ahead: f64, side: f64, radius: f64, tolerance: f64) -> (f64, f64) {
    let side = side.abs();
    let mut best = (f64::INFINITY, f64::INFINITY);
    // Turning toward the point (centre on its side), then away from it (centre opposite).
    for centre in [radius, -radius] {
        let (dx, dy) = (ahead, side - centre);
        let dc = dx.hypot(dy);
        // Angle of the vehicle as seen from the centre, and the direction of travel round it.
        let (start, turn) =
            if centre > 0.0 { (-std::f64::consts::FRAC_PI_2, 1.0) } else { (std::f64::consts::FRAC_PI_2, -1.0) };
        let toward = dy.atan2(dx);
        let (angle, line) = if dc >= radius {
            // Leave the circle on the tangent that runs through the point.
            let spread = (radius / dc).clamp(-1.0, 1.0).acos();
            let exit = toward - turn * spread;
            (
                (turn * (exit - start)).rem_euclid(std::f64::consts::TAU),
                ((dc * dc - radius * radius).max(0.0).sqrt() - tolerance).max(0.0),
            )
        } else if radius - dc <= tolerance {
            // The circle itself passes within the tolerance: fly round to its nearest point.
            ((turn * (toward - start)).rem_euclid(std::f64::consts::TAU), 0.0)
        } else {
            continue;
        };
        let arc = angle * radius;
        if arc + line < best.0 + best.1 {
            best = (arc, line);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn straight_ahead_needs_no_arc() {
        let (arc, line) = arc_then_line(100.0, 0.0, 20.0, 5.0);
        assert!(arc.abs() < 1e-9 && (line - 95.0).abs() < 1e-9, "{arc} {line}");
    }

    /// Fly the path back: an arc turning toward +side or -side, then the line, must end within the
    /// tolerance of the point, on one of the two circles.
    fn lands(ahead: f64, side: f64, radius: f64, tolerance: f64) -> bool {
        let (arc, line) = arc_then_line(ahead, side, radius, tolerance);
        let angle = arc / radius;
        [1.0, -1.0].iter().any(|turn| {
            let (x, y) = (radius * angle.sin(), turn * radius * (1.0 - angle.cos()));
            let (hx, hy) = (angle.cos(), turn * angle.sin());
            let (ex, ey) = (x + hx * line, y + hy * line);
            ((ex - ahead).hypot(ey - side) - tolerance.min(ahead.hypot(side))).abs() < 1e-6
                || (line == 0.0 && (ex - ahead).hypot(ey - side) <= tolerance + 1e-6)
        })
    }

    #[test]
    fn every_path_ends_at_the_point() {
        for &(a, s) in
            &[(-100.0, 0.0), (-100.0, 3.0), (5.0, 40.0), (-20.0, -7.0), (60.0, 60.0), (1.0, 19.0), (0.0, 10.0)]
        {
            for &(r, tol) in &[(10.0, 0.0), (10.0, 2.0), (3.0, 0.5)] {
                assert!(
                    lands(a, s, r, tol),
                    "({a}, {s}) radius {r} tolerance {tol}: {:?}",
                    arc_then_line(a, s, r, tol)
                );
            }
        }
    }

    #[test]
    fn a_point_behind_takes_a_little_more_than_half_a_circle() {
        let (arc, line) = arc_then_line(-100.0, 0.0, 10.0, 0.0);
        assert!(arc > PI * 10.0 && arc < 1.1 * PI * 10.0, "{arc}");
        assert!((line - 100.0).abs() < 1e-9, "{line}");
    }

    #[test]
    fn a_point_on_the_circle_is_a_pure_arc() {
        // Centre (0, 10); the point (10, 10) is a quarter turn round.
        let (arc, line) = arc_then_line(10.0, 10.0, 10.0, 0.0);
        assert!((arc - PI / 2.0 * 10.0).abs() < 1e-6 && line.abs() < 1e-6, "{arc} {line}");
    }

    #[test]
    fn a_point_inside_the_circle_is_reached_the_long_way() {
        // The centre of the turning circle itself: turning toward it never gets closer, so the path
        // turns the other way, past three quarters of a circle.
        let (arc, line) = arc_then_line(0.0, 10.0, 10.0, 1.0);
        assert!(arc > PI * 10.0, "{arc}");
        assert!(arc.is_finite() && line.is_finite());
        // A smaller circle reaches it with a quarter turn and a line.
        let (small_arc, small_line) = arc_then_line(0.0, 10.0, 2.0, 1.0);
        assert!(small_arc + small_line < 0.5 * (arc + line), "{small_arc} + {small_line}");
    }

    #[test]
    fn mirror_images_agree() {
        assert_eq!(arc_then_line(30.0, 12.0, 8.0, 2.0), arc_then_line(30.0, -12.0, 8.0, 2.0));
    }
}
