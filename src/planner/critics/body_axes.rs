//! Reaching a point with the heading held: the vehicle flies its forward and lateral body axes
//! independently, each a double integrator with its own acceleration and speed limits. A point is
//! reachable at time T when, on both axes at once, its offset lies between the farthest the axis
//! can get by T (driving toward its top speed) and the nearest (driving toward its lowest, which for
//! the forward axis is `vx_min`, usually 0). The arrival term uses this over open ground, where the
//! path-length estimate let a heading-held vehicle fly on at its forward top speed toward a target
//! lying far to its side: it drifted past it before its lateral speed could make up the offset,
//! and without flying backward it could never come back (a slow-sidestepping vehicle, 2 m/s
//! lateral, ended pressed against the map's bound 15 m past five of 24 targets).
//!
//! Frame: body axes, `ahead` along the heading and `side` to its right (m); speeds and limits per
//! axis in m/s and m/s^2. The response lags are left out: over the seconds this model spans, a
//! rate-limited lag changes a stopping distance by a few per cent.

/// One body axis: where the target's offset lies on it, the speed along it now, and its limits.
#[derive(Clone, Copy, Debug)]
pub struct Axis {
    /// The target's offset on this axis (m), and how far either side of it still counts.
    pub offset: f64,
    pub tolerance: f64,
    pub speed: f64,
    pub acceleration: f64,
    /// The lowest and highest speeds the axis may fly (m/s), lowest <= highest.
    pub lowest: f64,
    pub highest: f64,
    /// Seconds the axis has been flying freely before time 0 (its `speed` and `offset` are those
    /// of then): one axis may be steered from an earlier state than the other.
    pub head_start: f64,
}

impl Axis {
    /// Position (m) after `t` s driving the speed toward `to` at the axis's acceleration, then
    /// holding it.
    fn driven(&self, to: f64, t: f64) -> f64 {
        let change = to - self.speed;
        let ramp = change.abs() / self.acceleration;
        let a = change.signum() * self.acceleration;
        if t <= ramp {
            self.speed * t + 0.5 * a * t * t
        } else {
            self.speed * ramp + 0.5 * a * ramp * ramp + to * (t - ramp)
        }
    }

    /// Can the axis be within its tolerance of the offset at time `t`? Its reachable positions
    /// form one interval (the dynamics are linear and the controls a box), bounded by driving to
    /// either speed limit.
    fn reaches_at(&self, t: f64) -> bool {
        let t = t + self.head_start;
        self.driven(self.lowest, t) <= self.offset + self.tolerance
            && self.driven(self.highest, t) >= self.offset - self.tolerance
    }
}

/// Samples of the stretch before every axis has settled at its speed limits (`earliest_together`).
const SAMPLES: f64 = 32.0;

impl Axis {
    /// When driving to either speed limit has ended (s): past it each reach changes linearly.
    fn settled(&self) -> f64 {
        ((self.speed - self.lowest).abs().max((self.speed - self.highest).abs()) / self.acceleration - self.head_start)
            .max(0.0)
    }

    /// The earliest time from `t0` (at or past `settled`) at which the axis reaches its offset: past
    /// the ramps the farthest reach grows at `highest` and the nearest shrinks at `lowest` (or holds
    /// there, for a forward axis that cannot fly backward), so the times that reach form a half-line.
    fn reaching_after(&self, t0: f64) -> f64 {
        let t0 = t0 + self.head_start;
        let (near, far) = (self.driven(self.lowest, t0), self.driven(self.highest, t0));
        let (lo, hi) = (self.offset - self.tolerance, self.offset + self.tolerance);
        let far_enough = if far >= lo {
            t0
        } else if self.highest > 0.0 {
            t0 + (lo - far) / self.highest
        } else {
            f64::INFINITY
        };
        let near_enough = if near <= hi {
            t0
        } else if self.lowest < 0.0 {
            t0 + (near - hi) / -self.lowest
        } else {
            f64::INFINITY
        };
        far_enough.max(near_enough) - self.head_start
    }
}

/// Earliest time (s) at which both axes reach their offsets together, to within `resolution` s;
/// infinite if they never do (a target behind a vehicle that cannot fly backward, or one it will
/// drift past on one axis before it can make up the other).
pub fn earliest_together(axes: &[Axis; 2], resolution: f64) -> f64 {
    let both = |t: f64| axes.iter().all(|a| a.reaches_at(t));
    if both(0.0) {
        return 0.0;
    }
    // While an axis is still driving toward a limit, the times that reach can form more than one
    // interval (a target just ahead of a vehicle flying fast at it is reached while passing it,
    // and later only by coming back): sampled, then bisected within the first sample that reaches.
    let settled = axes[0].settled().max(axes[1].settled());
    let step = (settled / SAMPLES).max(resolution);
    let mut before = 0.0;
    while before < settled {
        let t = (before + step).min(settled);
        if both(t) {
            let (mut lo, mut hi) = (before, t);
            while hi - lo > resolution {
                let mid = 0.5 * (lo + hi);
                if both(mid) { hi = mid } else { lo = mid }
            }
            return hi;
        }
        before = t;
    }
    axes[0].reaching_after(settled).max(axes[1].reaching_after(settled))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn forward(offset: f64, speed: f64) -> Axis {
        Axis { offset, tolerance: 1.0, speed, acceleration: 1.0, lowest: 0.0, highest: 10.0, head_start: 0.0 }
    }
    fn lateral(offset: f64, speed: f64) -> Axis {
        Axis { offset, tolerance: 1.0, speed, acceleration: 1.0, lowest: -2.0, highest: 2.0, head_start: 0.0 }
    }

    #[test]
    fn one_axis_alone_is_the_least_time_on_a_line() {
        // 51 m ahead from rest, at 1 m/s^2 up to 10 m/s, within 1 m: 10 s of ramp (50 m), then 0
        // more: 10 s; a target already within the tolerance takes none.
        let t = earliest_together(&[forward(51.0, 0.0), lateral(0.0, 0.0)], 1e-3);
        assert!((t - 10.0).abs() < 2e-3, "{t}");
        assert_eq!(earliest_together(&[forward(0.5, 3.0), lateral(0.0, 0.0)], 1e-3), 0.0);
    }

    #[test]
    fn a_target_far_to_the_side_is_lost_by_flying_on_fast() {
        // 30 m ahead and 30 m to the side: from rest, the lateral axis needs 15.5 s (a 2 s ramp
        // to 2 m/s), and the forward axis can wait. At 9 m/s forward it stops 40 m on, past the
        // target, before the lateral axis is a third of the way: unreachable without flying back.
        let slow = earliest_together(&[forward(30.0, 0.0), lateral(30.0, 0.0)], 1e-3);
        assert!((slow - 15.5).abs() < 0.1, "{slow}");
        assert!(earliest_together(&[forward(30.0, 9.0), lateral(30.0, 0.0)], 1e-3).is_infinite());
        // Behind, it is unreachable at any speed; with backward flight allowed, it is not.
        assert!(earliest_together(&[forward(-20.0, 0.0), lateral(0.0, 0.0)], 1e-3).is_infinite());
        let backward = Axis { lowest: -3.0, ..forward(-20.0, 0.0) };
        assert!(earliest_together(&[backward, lateral(0.0, 0.0)], 1e-3).is_finite());
        // At 9 m/s, with the lateral axis steered from 12 s earlier (at rest, then 30 m further
        // across), it gets there: 3.5 s on, while the forward axis is still short of the target.
        let early = Axis { head_start: 12.0, ..lateral(30.0, 0.0) };
        let t = earliest_together(&[forward(30.0, 9.0), early], 1e-3);
        assert!((t - 3.5).abs() < 2e-3, "{t}");
    }

    #[test]
    fn passing_through_counts_as_reaching() {
        // 20 m ahead at 10 m/s: reached while passing, after about 1.9 s (within the 1 m tolerance).
        let t = earliest_together(&[forward(20.0, 10.0), lateral(0.0, 0.0)], 1e-3);
        assert!((t - 1.9).abs() < 0.01, "{t}");
    }
}
