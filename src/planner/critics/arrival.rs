//! Arrival: how soon will the vehicle be at the target if it flies this rollout and then does the
//! best it can? A terminal value: the rollout's duration plus an estimate of the time to go from its
//! end state along the shortest obstacle-free path (the navigation function). A rollout that leaves
//! the vehicle slow, pointing off the path or drifting sideways pays for the time it will need to
//! fix that, so each cycle prefers what arrives soonest rather than what gains most within the
//! horizon (which made the hybrid planner slower than its own non-holonomic subset). Where the
//! rollout's second half only loses what its first half made, the estimate from its halfway state
//! stands instead (`Arrival::way_off`).

use std::sync::Arc;

use super::body_axes::{Axis, earliest_together};
use super::turn_circle::arc_then_line;
use super::{Critic, CycleContext, bearing};
use crate::rollout::{Goal, Rollout, Waypoint};
use crate::vehicle::{Response, State, wrap_angle};
use crate::world::CostToGo;

/// At most this many stretches of path walked per estimate (`Arrival::walk`).
const WALK_STEPS: usize = 16;

pub struct Arrival {
    navigation: Arc<CostToGo>,
    response: Response,
    /// The mode may yaw; a holonomic planner holds its heading and must fly the path as it points.
    can_turn: bool,
    /// Time to go from the cycle's own state, s (set by `prepare`).
    reference: f64,
    /// The prediction horizon, s: how much of the path ahead the next cycles' rollouts will see.
    horizon: f64,
    /// Path length (m) to the target from the cycle's own state (set by `prepare`).
    start_length: f64,
    /// The same estimate toward a route's next waypoint, when the target is one flown through.
    beyond: Option<Box<Arrival>>,
}

impl Arrival {
    pub fn new(navigation: Arc<CostToGo>, response: Response, can_turn: bool, horizon: f64) -> Self {
        Arrival { navigation, response, can_turn, reference: 0.0, horizon, start_length: f64::INFINITY, beyond: None }
    }

    /// The same critic, estimating on past a waypoint flown through along `beyond`, the next
    /// waypoint's navigation function.
    pub fn with_beyond(self, beyond: Option<Arc<CostToGo>>) -> Self {
        let next = beyond.map(|nav| Box::new(Arrival::new(nav, self.response.clone(), self.can_turn, self.horizon)));
        Arrival { beyond: next, ..self }
    }

    /// Estimated time (s) from `s` to the target: turn onto the path, shed lateral speed, then fly the
    /// remaining path length at the vehicle's acceleration and top speed. Off the navigation grid (or
    /// where the target cannot be reached from), the straight line stands in for the path.
    pub fn time_to_go(&self, s: &State, goal: &Goal) -> f64 {
        let nav = &self.navigation;
        let (length, way) = match nav.at_and_descent(s.x, s.y) {
            (d, Some(way)) if d.is_finite() => (d, way),
            _ => (goal.distance(s.x, s.y), bearing((s.x, s.y), goal.position)),
        };
        let remaining = (length - goal.radius).max(0.0);
        if remaining == 0.0 {
            return 0.0;
        }
        let v = &s.velocity;
        let (sin, cos) = s.heading.sin_cos();
        let (north, east) = (v.vx * cos - v.vy * sin, v.vx * sin + v.vy * cos);
        let along = (north * way.cos() + east * way.sin()).max(0.0);
        let off = wrap_angle(way - s.heading);
        let car = &self.response.vehicle;
        // The top speed below the transition (TRC, or a heading held).
        let vc = car.transition_speed.min(car.vx_max);
        if self.can_turn {
            // Turn at the current speed's rate, or slow to the transition speed first and turn at
            // the hover rate, whichever is sooner; the time lost is what `turn_loss` gives.
            let slowing = (v.vx - vc).max(0.0) / car.ax_max;
            let lost = turn_loss(off.abs());
            let turning = (lost / self.response.turn_limit(v.vx.max(0.0))).min(slowing + lost / car.omega_max);
            // Flying backward (only with `vx_min < 0`), the vehicle must first stop: counted as at
            // rest, a rollout that ended backing off cost nothing for it, and a vehicle that may fly
            // backward alternated between backing off and nosing in by a post (seed 97's forest).
            let turning = turning.max((-v.vx).max(0.0) / car.ax_max);
            // While lateral speed dies out the vehicle stays in TRC, at or below v_c.
            let settling = self.response.lateral_settling_time(v.vy);
            let held = capped_then_free(remaining, along, car.ax_max, vc, settling, car.vx_max);
            let along_path = turning
                + held.max(least_time_ending(remaining, along, car.ax_max, car.vx_max, self.arrival_speed(goal)));
            // The circle is drawn over open ground: only where the path runs straight to the target.
            let in_sight = length <= 1.05 * goal.distance(s.x, s.y) + goal.radius;
            if in_sight { along_path.max(self.through_turn_circle(s, goal)) } else { along_path }
        } else {
            // Heading held: the path's direction is fixed in the body frame, and so are the speed and
            // acceleration the vehicle can make along it (each direction's, `limits`).
            let limits = |way: f64| self.held_limits(s.heading, way);
            let Some((top, accel)) = self.walk(s, way, remaining, limits) else { return f64::INFINITY };
            let time = least_time(remaining, along.min(top), accel, top).max(least_time_ending(
                remaining,
                along.min(top),
                accel,
                top,
                self.arrival_speed(goal),
            ));
            // Beyond that, the path bends in ways the next cycles will see: the rest at the speed
            // straight ahead.
            let beyond = (remaining - top * self.horizon).max(0.0);
            time + beyond * (1.0 / vc - 1.0 / top)
        }
    }

    /// Has a heading-held vehicle that flies `r` passed the point of no return: over open ground,
    /// can its body axes, each on its own (`body_axes`), no longer get it to the target together?
    /// The path's speed alone let it keep a forward speed it could not shed before drifting past a
    /// target far to its side, and without flying backward it never came back (a vehicle with
    /// 2 m/s of lateral speed ended 15 m past 5 of 24 targets, pressed against the map's bound).
    ///
    /// The forward axis is taken from the rollout's end, the lateral one from its first control
    /// period on (the one part surely flown), as if free since then: the rollout's held lateral
    /// command is never flown for 5 s either. Both from the end, it slowed every approach round a
    /// wall's end, where the lateral speed could only come once past it (paper vehicle, suite seed
    /// 11, median time 1 % longer, one flight 10 %). As a time rather than a yes or no, the lateral
    /// axis's alone held a vehicle at rest in a bent corridor, where no forward speed reached sooner.
    fn past_return(&self, r: &Rollout, goal: &Goal) -> bool {
        if self.can_turn {
            return false;
        }
        let (s, first) = (&r.end, &r.first.state);
        let length = self.navigation.at(s.x, s.y);
        let in_sight = length.is_finite() && length <= 1.05 * goal.distance(s.x, s.y) + goal.radius;
        if !in_sight || goal.distance(s.x, s.y) <= goal.radius {
            return false;
        }
        let car = &self.response.vehicle;
        // Body axes of the held heading.
        let (sin, cos) = s.heading.sin_cos();
        let ahead = (goal.position[0] - s.x) * cos + (goal.position[1] - s.y) * sin;
        let side = -(goal.position[0] - first.x) * sin + (goal.position[1] - first.y) * cos;
        // The square round the target's disc stands in for it: optimistic only at its corners.
        let forward = Axis {
            offset: ahead,
            tolerance: goal.radius,
            speed: s.velocity.vx,
            acceleration: car.ax_max,
            lowest: car.vx_min,
            highest: car.transition_speed.min(car.vx_max),
            head_start: 0.0,
        };
        let lateral = Axis {
            offset: side,
            tolerance: goal.radius,
            speed: first.velocity.vy,
            acceleration: car.ay_max,
            lowest: -car.vy_max,
            highest: car.vy_max,
            head_start: (r.duration - self.response.dt).max(0.0),
        };
        earliest_together(&[forward, lateral], 0.01 * self.response.dt).is_infinite()
    }

    /// The speed (m/s) and acceleration (m/s^2) a heading-held vehicle makes over the next
    /// horizon's flight of its path from `s`: the path walked from `s` (leaving in direction `way`)
    /// in up to `WALK_STEPS` stretches, each at the top speed and acceleration `limits` gives its
    /// own direction; the speed is their harmonic mean over time, the acceleration over distance.
    /// `None` where the path needs, at first or for more than a footprint's diameter, a direction
    /// the vehicle cannot fly (backward, without `vx_min < 0`).
    ///
    /// The acceleration was the first stretch's alone: a vehicle that accelerates faster sideways
    /// than ahead, at a wall's face, was charged the sideways rate for the long way round (a few
    /// metres sideways, then 58 m ahead) and the forward rate for the short one (40 m ahead), found
    /// them equal, and alternated between them for good. Over the walked path, 20 random vehicles
    /// on 12 maps each reached 469 against 460 of 480 maps heading-held, and the suite's flights
    /// kept their outcomes but for the posts family's chaos (docs/decisions.md, "A heading-held
    /// vehicle accelerates as its path allows").
    ///
    /// Counted for the whole path, the speed of the path's present direction held a robot
    /// (v_c = vy_max) still where its path ran diagonally (faster than straight ahead), and a 4 m
    /// vehicle at rest in open air 40 m short of the corner it had to sidestep round (a steep path,
    /// slower): each metre flown on changed the direction, and so the whole path's speed, more than
    /// it gained. Counted for one horizon's flight and the rest at the speed straight ahead, it
    /// held a tiny vehicle at the end of a wall across its heading: its path ran sideways there
    /// (fast) for 2 m and then straight ahead, and staying put kept the sideways speed for all
    /// 15 m of the horizon's path.
    fn walk(&self, s: &State, way: f64, remaining: f64, limits: impl Fn(f64) -> (f64, f64)) -> Option<(f64, f64)> {
        let nav = &self.navigation;
        let floor = 1e-3 * self.response.vehicle.vx_max;
        let (first, first_accel) = limits(way);
        if first < floor {
            return None;
        }
        let length = (first * self.horizon).min(remaining);
        let step = (length / WALK_STEPS as f64).max(nav.spacing());
        let (mut x, mut y, mut direction) = (s.x, s.y, way);
        let (mut walked, mut spent, mut blocked, mut per_accel) = (0.0, 0.0, 0.0, 0.0);
        while walked < length - 1e-9 && spent < self.horizon {
            let (v, a) = if walked == 0.0 { (first, first_accel) } else { limits(direction) };
            let h = step.min(length - walked);
            per_accel += h / a;
            if v < floor {
                // The path's direction wavers near obstacles (among posts it points back for a
                // stretch or two): only a stretch the vehicle cannot fly longer than its footprint
                // is a path it cannot follow. Ending the estimate at the first such stretch
                // stalled robots among posts (seed 141, posts 17 -> 11 of 20 arrivals); walking on
                // regardless left the tiny vehicle at the wall's end.
                blocked += h;
                if blocked > 2.0 * self.response.vehicle.keep_out() {
                    return None;
                }
            } else {
                spent += h / v;
            }
            x += h * direction.cos();
            y += h * direction.sin();
            walked += h;
            match nav.at_and_descent(x, y) {
                (d, Some(w)) if d.is_finite() => direction = w,
                _ => break,
            }
        }
        let accel = if per_accel > 0.0 { walked / per_accel } else { first_accel };
        Some((if spent > 0.0 { walked / spent } else { first }, accel))
    }

    /// Where the vehicle may leave the rollout for the estimate's way on, short of its end: its
    /// halfway state. The planner replans every control period, so the second half of a held
    /// command is never flown as held; charged from the end alone, a rollout that ran past the
    /// target, or turned on past the path's direction, paid for a second half no one would fly,
    /// and the planner kept to commands whose whole horizon looked good (the hybrid braking to a
    /// crawl in a city street for a line it then did not keep; development seeds 5 and 72, hybrid
    /// within 1.05 x of the best other mode 125 and 124 of 140 before, 133 and 132 after).
    ///
    /// Only for a mode that turns onto its path (the heading-held estimate has its own point of
    /// no return), for a rollout flown whole (one cut short would meet an obstacle: credited,
    /// commands nosing into posts set the cycle's best arrival and held a robot at rest), and where
    /// the first half makes ground along the path: waiting, credited, costs half a horizon rather
    /// than a whole one, and a robot among posts waited for good.
    fn way_off<'r>(&self, r: &'r Rollout) -> Option<&'r Waypoint> {
        if !self.can_turn || r.cut || r.arrival.is_some() {
            return None;
        }
        let nav = &self.navigation;
        r.halfway.as_ref().filter(|w| nav.at(w.state.x, w.state.y) < self.start_length - nav.spacing())
    }

    /// Fastest forward speed (m/s) at which the vehicle may enter the target's disc and still come
    /// to rest inside the room the target leaves: the braking distance over the disc's radius plus
    /// the target's clearance. A target 20 m short of a wall cannot be crossed at top speed; the
    /// braking check forbids it in the last seconds, and an estimate that allowed it sent the
    /// vehicle at 30 m/s at the target and then round a loop back to it.
    fn arrival_speed(&self, goal: &Goal) -> f64 {
        // A waypoint flown through leaves all the room there is past it.
        if goal.then.is_some() {
            return f64::INFINITY;
        }
        let room = self.navigation.goal_clearance - self.response.vehicle.reach() + goal.radius;
        (2.0 * self.response.vehicle.ax_max * room.max(0.0)).sqrt()
    }

    /// The top speed and acceleration (m/s, m/s^2) of a vehicle holding `heading` along the world
    /// direction `way`: its forward limits (below the transition speed) and lateral ones, each
    /// along its own body axis.
    fn held_limits(&self, heading: f64, way: f64) -> (f64, f64) {
        let car = &self.response.vehicle;
        let vc = car.transition_speed.min(car.vx_max);
        let off = wrap_angle(way - heading);
        let (c, l) = (off.cos(), off.sin().abs());
        let forward_top = if c > 0.0 {
            vc / c
        } else if c < 0.0 {
            -car.vx_min / -c
        } else {
            f64::INFINITY
        };
        let lateral_top = if l > 0.0 { car.vy_max / l } else { f64::INFINITY };
        let accel = (car.ax_max / c.abs().max(1e-9)).min(car.ay_max / l.max(1e-9));
        (forward_top.min(lateral_top), accel)
    }

    /// [`time_to_go`](Self::time_to_go) from `s`, and on along the route past the target if it is a
    /// waypoint flown through: the vehicle taken to come in along the line from `s`, at its speed.
    fn to_go(&self, s: &State, goal: &Goal) -> f64 {
        let here = self.time_to_go(s, goal);
        if goal.then.is_none() {
            return here;
        }
        let way = bearing((s.x, s.y), goal.position);
        let speed = s.velocity.vx.hypot(s.velocity.vy);
        let heading = if self.can_turn { way } else { s.heading };
        let (sin, cos) = wrap_angle(way - heading).sin_cos();
        let velocity = crate::vehicle::Velocity { vx: speed * cos, vy: speed * sin, omega: 0.0 };
        let there = State { x: goal.position[0], y: goal.position[1], heading, velocity };
        here + self.onward(&there, goal)
    }

    /// Time (s) from `s`, at a waypoint flown through, on along the route: to the next waypoint by
    /// its own navigation function (`beyond`, the estimate every rollout gets toward a target), then
    /// the rest of the route at top speed. 0 past a route's last waypoint or a lone goal; without
    /// the next leg's navigation function, the straight line to it at top speed.
    fn onward(&self, s: &State, goal: &Goal) -> f64 {
        let Some(then) = goal.then else { return 0.0 };
        let top = self.response.vehicle.vx_max;
        let Some(beyond) = &self.beyond else {
            return ((then.next[0] - s.x).hypot(then.next[1] - s.y) + then.rest) / top;
        };
        // The next waypoint is flown through too unless it is the last: no slowing for it.
        let through = (then.rest > 0.0).then_some(then);
        beyond.time_to_go(s, &Goal { position: then.next, radius: then.radius, then: through }) + then.rest / top
    }

    /// Near the target, the time (s) to reach it over open ground through a turn circle, at the
    /// current speed or after slowing to a fraction of it (a smaller circle), whichever is sooner.
    /// The path-length estimate turns on the spot; a vehicle whose circle holds the target never
    /// gets there by turning, so without this an orbit round the target looked one turn away
    /// forever and the planner never chose to slow down (non-holonomic stalls in the forest).
    fn through_turn_circle(&self, s: &State, goal: &Goal) -> f64 {
        let car = &self.response.vehicle;
        let u = s.velocity.vx.max(0.0);
        let (dx, dy) = (goal.position[0] - s.x, goal.position[1] - s.y);
        let distance = dx.hypot(dy);
        let radius_now = u / self.response.turn_limit(u);
        // Farther than the circle's diameter (plus the disc) the target lies outside both turning
        // circles: turning toward it reaches it, and the path-length estimate holds.
        if u <= 0.0 || distance > 2.0 * radius_now + goal.radius {
            return 0.0;
        }
        let (sin, cos) = s.heading.sin_cos();
        let (ahead, side) = (dx * cos + dy * sin, -dx * sin + dy * cos);
        let vc = car.transition_speed.min(car.vx_max);
        let all = [u, 0.5 * u, 0.25 * u, 0.125 * u, vc];
        // The transition speed is a candidate only above it.
        let speeds = if u > vc { &all[..] } else { &all[..4] };
        let on_the_spot = u / car.ax_max
            + side.atan2(ahead).abs() / car.omega_max
            + least_time((distance - goal.radius).max(0.0), 0.0, car.ax_max, car.vx_max);
        speeds.iter().fold(on_the_spot, |best, &speed| {
            let (arc, line) = arc_then_line(ahead, side, speed / self.response.turn_limit(speed), goal.radius);
            best.min((u - speed) / car.ax_max + arc / speed + least_time(line, speed, car.ax_max, car.vx_max))
        })
    }
}

/// Seconds lost, times the turn rate (rad/s), by turning through `off` radians onto the path while
/// flying on at a constant speed: the turn itself makes good only sin(off) / off of its length along
/// the path (off - sin(off)), and it ends offset from the path, which an S-turn through half the angle
/// each way takes back (2 (off/2 - sin(off/2))). Turning counted as time standing still (`off`
/// itself) charged a 0.3 rad correction at 20 m/s 1.7 s where it costs under 0.1 s: the planner
/// then held the hybrid at the transition speed, where it turns fastest, and its flights were no
/// faster than its non-holonomic subset's (suite seed 91: hybrid time / t_lb 1.58, 117 of 140 maps
/// within 1.05 x the best other mode). Pointing backward (off = pi) it costs more than the turn
/// itself (pi + 2 (pi/2 - 1), about 4.3 rad against pi).
pub fn turn_loss(off: f64) -> f64 {
    let half = 0.5 * off;
    (off - off.sin()) + 2.0 * (half - half.sin())
}

/// Least time (s) to cover `length` m from speed `u` at acceleration (and deceleration) `a` up to
/// `top`, arriving no faster than `v_end`. If the vehicle cannot slow to `v_end` within the
/// length, it overshoots: the time to brake to rest and come back over the overshoot from rest.
pub fn least_time_ending(length: f64, u: f64, a: f64, top: f64, v_end: f64) -> f64 {
    if v_end >= top {
        return least_time(length, u, a, top);
    }
    if u > v_end && (u * u - v_end * v_end) / (2.0 * a) > length {
        let overshoot = u * u / (2.0 * a) - length;
        return u / a + 2.0 * (overshoot / a).sqrt();
    }
    let peak = ((2.0 * a * length + u * u + v_end * v_end) / 2.0).sqrt().min(top).max(u);
    let ramps = (peak * peak - u * u) / (2.0 * a) + (peak * peak - v_end * v_end) / (2.0 * a);
    (peak - u) / a + (peak - v_end) / a + (length - ramps).max(0.0) / peak
}

/// Least time (s) to cover `length` m starting at speed `u` with acceleration `a` up to `top` (m/s),
/// not needing to stop at the end.
pub fn least_time(length: f64, u: f64, a: f64, top: f64) -> f64 {
    if u >= top {
        return length / top;
    }
    let ramp = (top * top - u * u) / (2.0 * a);
    if length >= ramp { (top - u) / a + (length - ramp) / top } else { ((u * u + 2.0 * a * length).sqrt() - u) / a }
}

/// Least time (s) to cover `length` m from speed `u` at acceleration `a` when the speed may not exceed
/// `cap` for the first `capped` seconds and `top` after that.
pub fn capped_then_free(length: f64, u: f64, a: f64, cap: f64, capped: f64, top: f64) -> f64 {
    if capped <= 0.0 || cap >= top {
        return least_time(length, u, a, top);
    }
    let u = u.min(cap);
    let ramp = (cap - u) / a;
    let (covered, speed) = if capped >= ramp {
        ((cap * cap - u * u) / (2.0 * a) + cap * (capped - ramp), cap)
    } else {
        (u * capped + 0.5 * a * capped * capped, u + a * capped)
    };
    if covered >= length { least_time(length, u, a, cap) } else { capped + least_time(length - covered, speed, a, top) }
}

impl Critic for Arrival {
    fn prepare(&mut self, cx: &CycleContext) {
        // Only differences between rollouts count (`normalise`), so the reference is a shift. A
        // heading-held vehicle whose path at first points backward has none: subtracted, it made
        // every rollout's loss infinite, and the vehicle hovered at a corridor's mouth for good
        // though a sidestep led onto a path it could fly (large vehicle, corridor maps).
        let reference = self.to_go(cx.state, cx.goal);
        self.start_length = self.navigation.at(cx.state.x, cx.state.y);
        self.reference = if reference.is_finite() { reference } else { 0.0 };
    }
    /// Minus the horizons this rollout loses against the estimate from the cycle's own state;
    /// `normalise` places it against the cycle's soonest arrival.
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        let (elapsed, to_go) = match r.arrival {
            // Entering the disc faster than the target's room allows is not arriving: the excess
            // speed must be shed past it and the way back flown (twice the time to shed it).
            Some(t) => {
                let shed = (r.end.velocity.vx - self.arrival_speed(cx.goal)).max(0.0);
                (t, 2.0 * shed / self.response.vehicle.ax_max + self.onward(&r.end, cx.goal))
            }
            None if self.past_return(r, cx.goal) => return f64::NEG_INFINITY,
            None => (r.duration, self.to_go(&r.end, cx.goal)),
        };
        // Seconds flown close to obstacles count on top (`Rollout::proximity`), as the navigation
        // function charges the metres after them.
        let mut lost = elapsed + r.proximity + to_go - self.reference;
        if let Some(w) = self.way_off(r) {
            lost = lost.min(w.t + w.proximity + self.to_go(&w.state, cx.goal) - self.reference);
        }
        // A rollout cut short before a contact shows what it loses over its own length only: set
        // beside rollouts flown for the whole horizon, one that loses time is counted as losing it
        // at the same rate for the horizon (one that gains keeps what it showed). Counted as it
        // was, a vehicle pressed against the map's bound past its target chose, cycle after
        // cycle, the commands that nose into the bound and end after 0.2-0.6 s having lost 0.5-
        // 1.3 s over the turns away from it, which lose 4-10 s over 5 s by the same estimate (its
        // reference from the present state is optimistic), and crept along the bound for good
        // (non-holonomic, suite seed 91's corridor map 6 and wall maps 6, 8 and 11).
        if r.cut && lost > 0.0 && r.duration > 0.0 {
            lost *= (cx.horizon / r.duration).max(1.0);
        }
        if !lost.is_finite() {
            return f64::NEG_INFINITY;
        }
        -lost / cx.horizon
    }
    /// 1 / (1 + 0.5 x) for a rollout that arrives x horizons after the soonest eligible one: the
    /// progress term's slope of 0.5 per horizon near the best, so the weights keep their meaning,
    /// and never flat. Measured against the estimate from the current state alone, every candidate
    /// scored 0 when that estimate was optimistic (a fast approach that will overshoot); measured
    /// against every candidate, a straight line out of bounds set the best and every command that
    /// could be flown clamped to 0, so the term stopped choosing and the vehicle turned away from
    /// the target at its full rate (forest maps, non-holonomic).
    fn normalise(&self, values: &mut [f64], eligible: &[bool]) {
        let best_of = |only_eligible: bool| {
            values
                .iter()
                .zip(eligible)
                .filter(|(_, e)| **e || !only_eligible)
                .map(|(v, _)| *v)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let best = Some(best_of(true)).filter(|b| b.is_finite()).unwrap_or_else(|| best_of(false));
        for v in values {
            let behind = if best.is_finite() { (best - *v).max(0.0) } else { 0.0 };
            *v = if v.is_finite() { 1.0 / (1.0 + 0.5 * behind) } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_time_by_hand() {
        // From rest, 4 m/s^2 to 30 m/s takes 7.5 s over 112.5 m; 200 m is 7.5 + 87.5 / 30 s.
        assert!((least_time(200.0, 0.0, 4.0, 30.0) - (7.5 + 87.5 / 30.0)).abs() < 1e-12);
        // 50 m from rest never reaches top speed: sqrt(2 * 50 / 4) = 5 s.
        assert!((least_time(50.0, 0.0, 4.0, 30.0) - 5.0).abs() < 1e-12);
        assert!((least_time(60.0, 30.0, 4.0, 30.0) - 2.0).abs() < 1e-12);
        // Held at 15 m/s for 10 s (150 m), then 4 m/s^2 to 30 m/s (84.375 m in 3.75 s): 300 m take
        // 10 + 3.75 + 65.625 / 30 s.
        let t = capped_then_free(300.0, 15.0, 4.0, 15.0, 10.0, 30.0);
        assert!((t - (13.75 + 65.625 / 30.0)).abs() < 1e-12, "{t}");
        assert!((capped_then_free(100.0, 15.0, 4.0, 15.0, 10.0, 30.0) - 100.0 / 15.0).abs() < 1e-12);
    }

    #[test]
    fn least_time_ending_by_hand() {
        // No end limit below the top speed: the plain least time.
        assert_eq!(least_time_ending(200.0, 0.0, 4.0, 30.0, 30.0), least_time(200.0, 0.0, 4.0, 30.0));
        // From rest to rest over 100 m at 4 m/s^2, top 30: a triangle peaking at 20 m/s, 10 s.
        assert!((least_time_ending(100.0, 0.0, 4.0, 30.0, 0.0) - 10.0).abs() < 1e-12);
        // 300 m from 30 m/s, ending at 10 m/s: cruise, then 7.5 - 2.5 = 5 s braking over 100 m.
        assert!((least_time_ending(300.0, 30.0, 4.0, 30.0, 10.0) - (200.0 / 30.0 + 5.0)).abs() < 1e-12);
        // 50 m at 30 m/s cannot end at rest (112.5 m needed): brake 7.5 s, come back 62.5 m from rest.
        assert!((least_time_ending(50.0, 30.0, 4.0, 30.0, 0.0) - (7.5 + 2.0 * (62.5f64 / 4.0).sqrt())).abs() < 1e-12);
    }

    #[test]
    fn a_holonomic_estimate_counts_a_diagonal_speed_for_one_horizon_only() {
        use crate::envelope::EnvelopeReading;
        use crate::vehicle::{Vehicle, Velocity};
        use crate::world::{Bounds, ClearanceField, World};
        // A robot whose lateral speed equals its forward one makes 2.1 m/s on a diagonal and
        // 1.5 m/s straight ahead; its target lies 200 m away on a diagonal, over open ground.
        let v = Vehicle {
            vx_max: 3.0,
            vy_max: 1.5,
            ax_max: 1.5,
            ay_max: 1.5,
            transition_speed: 1.5,
            radius: 0.3,
            ..Vehicle::default()
        };
        let bounds = Bounds { min: [-10.0, -10.0], max: [160.0, 160.0] };
        let field = ClearanceField::build(&World::new(vec![], Some(bounds)), 10.0, 0.25, 1_000_000);
        let target = [141.42, 141.42];
        let nav = CostToGo::build(&field, &bounds, target, v.reach(), 0.0, 1.0, 1_000_000);
        let arrival = Arrival::new(Arc::new(nav), Response::new(&v, 0.2, EnvelopeReading::Coordinated), false, 5.0);
        let goal = Goal { position: target, radius: 1.0, then: None };
        let t = arrival.time_to_go(&State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::ZERO }, &goal);
        let (diagonal, straight) = (1.5 * std::f64::consts::SQRT_2, 1.5);
        let remaining = 200.0 - 1.0;
        // Within the grid's error: the first 5 s of path at the diagonal's speed, the rest straight.
        let expected = 5.0 + (remaining - 5.0 * diagonal) / straight;
        assert!(
            t > 0.95 * expected && t < 1.1 * expected,
            "{t} s against about {expected} s (all diagonal: {} s)",
            remaining / diagonal
        );
    }

    #[test]
    fn a_holonomic_estimate_counts_a_steep_path_for_one_horizon_only() {
        use crate::envelope::EnvelopeReading;
        use crate::vehicle::{Vehicle, Velocity};
        use crate::world::{Bounds, ClearanceField, World};
        // A large vehicle with little lateral speed (4 m/s against 15 m/s straight ahead) whose
        // target lies 200 m away, 60 degrees off its heading, over open ground: 4.6 m/s along
        // that direction.
        let v = Vehicle {
            vx_max: 35.0,
            vy_max: 4.0,
            ax_max: 3.0,
            ay_max: 2.0,
            transition_speed: 15.0,
            radius: 4.0,
            ..Vehicle::default()
        };
        let bounds = Bounds { min: [-20.0, -20.0], max: [200.0, 200.0] };
        let field = ClearanceField::build(&World::new(vec![], Some(bounds)), 10.0, 0.5, 1_000_000);
        let (sin, cos) = 60f64.to_radians().sin_cos();
        let target = [200.0 * cos, 200.0 * sin];
        let nav = CostToGo::build(&field, &bounds, target, v.reach(), 0.0, 1.0, 1_000_000);
        let arrival = Arrival::new(Arc::new(nav), Response::new(&v, 0.2, EnvelopeReading::Coordinated), false, 5.0);
        let goal = Goal { position: target, radius: 1.0, then: None };
        let t = arrival.time_to_go(&State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::ZERO }, &goal);
        let (top, accel, remaining) = (v.vy_max / sin, v.ay_max / sin, 199.0);
        // Within the grid's error: one horizon's flight of the path at its present direction's
        // speed, the rest at the speed straight ahead.
        let expected = least_time(remaining, 0.0, accel, top) + (remaining - 5.0 * top) * (1.0 / 15.0 - 1.0 / top);
        assert!(
            t > 0.9 * expected && t < 1.1 * expected,
            "{t} s against about {expected} s (all at {top:.2} m/s: {} s)",
            remaining / top
        );
    }

    #[test]
    fn a_holonomic_vehicle_further_along_its_path_has_less_time_to_go() {
        use crate::envelope::EnvelopeReading;
        use crate::vehicle::{Vehicle, Velocity};
        use crate::world::{Bounds, ClearanceField, Obstacle, ObstacleShape, World};
        // A tiny heading-held vehicle (3 m/s sideways, 1.5 m/s straight ahead) pointing at the end
        // face of a wall across its way (x = 10..12, y below 0); its target lies beyond the wall.
        // Its path runs 2.5 m sideways round the wall's end, then straight ahead.
        let v = Vehicle {
            vx_max: 3.0,
            vy_max: 3.0,
            ax_max: 3.0,
            ay_max: 3.0,
            omega_max: 3.0,
            omega_dot_max: 6.0,
            transition_speed: 1.5,
            radius: 0.12,
            ..Vehicle::default()
        };
        let bounds = Bounds { min: [-5.0, -45.0], max: [60.0, 20.0] };
        let wall = Obstacle::new(ObstacleShape::Rectangle { center: [11.0, -20.0], size: [2.0, 40.0], rotation: 0.0 })
            .unwrap();
        let field = ClearanceField::build(&World::new(vec![wall], Some(bounds)), 5.0, 0.05, 10_000_000);
        let target = [50.0, -2.0];
        let nav = CostToGo::build(&field, &bounds, target, v.reach(), 0.0, 0.08, 10_000_000);
        let arrival = Arrival::new(Arc::new(nav), Response::new(&v, 0.2, EnvelopeReading::Coordinated), false, 5.0);
        let goal = Goal { position: target, radius: 1.0, then: None };
        let at = |x: f64, y: f64| arrival.time_to_go(&State { x, y, heading: 0.0, velocity: Velocity::ZERO }, &goal);
        let (here, round_the_end) = (at(9.5, -2.0), at(9.5, 0.6));
        // Flying 2.6 m sideways to get there takes at least 2.6 / 3 s more.
        assert!(here > round_the_end + 2.6 / 3.0, "{here} s at the wall's end, {round_the_end} s round it");
    }

    #[test]
    fn a_holonomic_estimate_accelerates_as_its_path_allows_not_as_its_first_stretch_does() {
        use crate::envelope::EnvelopeReading;
        use crate::vehicle::{Vehicle, Velocity};
        use crate::world::{Bounds, ClearanceField, Obstacle, ObstacleShape, World};
        // A heading-held vehicle that accelerates slowly ahead (1.4 m/s^2) and fast sideways
        // (2.8 m/s^2), and may back off at 5.3 m/s, in front of a wall across its way (x = 18.5 to
        // 21.5, y = -13 to 6.3); its target lies beyond the wall's east end. Just past that end the
        // path runs 40 m straight ahead; by the west end it runs a few metres sideways and then
        // 58 m ahead. Charged the first
        // stretch's acceleration for the whole path, the long way round looked sooner and the
        // vehicle alternated sides at the wall's face for good (random vehicle 7703, wall maps).
        let v = Vehicle {
            vx_max: 33.8,
            vx_min: -5.3,
            vy_max: 13.0,
            ax_max: 1.38,
            ay_max: 2.84,
            transition_speed: 17.7,
            radius: 1.41,
            ..Vehicle::default()
        };
        let bounds = Bounds { min: [-10.0, -60.0], max: [80.0, 60.0] };
        let wall = Obstacle::new(ObstacleShape::Rectangle { center: [20.0, -3.35], size: [3.0, 19.3], rotation: 0.0 })
            .unwrap();
        let field = ClearanceField::build(&World::new(vec![wall], Some(bounds)), 10.0, 0.25, 10_000_000);
        let target = [60.0, 9.3];
        let nav = CostToGo::build(&field, &bounds, target, v.reach(), 0.0, 0.5, 10_000_000);
        let arrival = Arrival::new(Arc::new(nav), Response::new(&v, 0.2, EnvelopeReading::Coordinated), false, 5.0);
        let goal = Goal { position: target, radius: 5.0, then: None };
        let at = |y: f64| arrival.time_to_go(&State { x: 16.0, y, heading: 0.0, velocity: Velocity::ZERO }, &goal);
        let (east, west) = (at(8.4), at(-9.1));
        // 18 m shorter at the slower acceleration: sooner (by 0.5 s; the other way round, 1.3 s).
        assert!(east + 0.25 < west, "{east} s past the east end, {west} s by the west end");
    }

    #[test]
    fn a_rollout_cut_short_is_charged_its_rate_of_loss_over_the_horizon() {
        use crate::critics::tests::{context, rollout_ending_at};
        use crate::envelope::EnvelopeReading;
        use crate::world::{Bounds, ClearanceField, World};
        // At rest heading north, target 100 m north over open ground. Two rollouts end where they
        // began, so each loses what it flew: one cut short after 0.4 s (it would have touched),
        // one flown for the whole 5 s. Uncut, the short one loses 0.4 s and outranks the long
        // one; counted at its rate over the horizon, it loses the same 5 s.
        let (state, goal, vehicle) = context();
        let bounds = Bounds { min: [-20.0, -20.0], max: [120.0, 20.0] };
        let field = ClearanceField::build(&World::new(vec![], Some(bounds)), 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, goal.position, vehicle.reach(), 0.0, 1.0, 1_000_000);
        let mut arrival =
            Arrival::new(Arc::new(nav), Response::new(&vehicle, 0.2, EnvelopeReading::Coordinated), true, 5.0);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        arrival.prepare(&cx);
        let full = rollout_ending_at(0.0, 0.0, 0.0);
        let mut short = full;
        short.duration = 0.4;
        let uncut = arrival.score(&cx, &short);
        short.cut = true;
        let (cut, whole) = (arrival.score(&cx, &short), arrival.score(&cx, &full));
        assert!(uncut > whole, "{uncut} {whole}");
        assert!((cut - whole).abs() < 1e-9, "cut {cut}, whole {whole}");
        // A cut rollout that gained on the estimate keeps what it showed, no more.
        let mut ahead = rollout_ending_at(20.0, 0.0, 0.0);
        ahead.duration = 0.4;
        let plain = arrival.score(&cx, &ahead);
        ahead.cut = true;
        assert_eq!(arrival.score(&cx, &ahead), plain);
    }

    #[test]
    fn a_rollout_whose_second_half_loses_ground_is_charged_from_its_halfway_state() {
        use crate::critics::tests::{context, rollout_ending_at};
        use crate::envelope::EnvelopeReading;
        use crate::vehicle::Velocity;
        use crate::world::{Bounds, ClearanceField, World};
        // At rest heading north, target 100 m north over open ground. A rollout is 40 m on at
        // 20 m/s by its halfway (2.4 s) and then turns away: it ends 50 m on, heading east.
        let (state, goal, vehicle) = context();
        let bounds = Bounds { min: [-20.0, -60.0], max: [120.0, 60.0] };
        let field = ClearanceField::build(&World::new(vec![], Some(bounds)), 10.0, 0.25, 1_000_000);
        let nav = Arc::new(CostToGo::build(&field, &bounds, goal.position, vehicle.reach(), 0.0, 1.0, 1_000_000));
        let response = Response::new(&vehicle, 0.2, EnvelopeReading::Coordinated);
        let mut arrival = Arrival::new(nav, response.clone(), true, 5.0);
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        arrival.prepare(&cx);
        let at = |x: f64, heading: f64, vx: f64| State { x, y: 0.0, heading, velocity: Velocity::new(vx, 0.0, 0.0) };
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        r.end = at(50.0, std::f64::consts::FRAC_PI_2, 20.0);
        let from_end = arrival.score(&cx, &r);
        let halfway = Waypoint { t: 2.4, state: at(40.0, 0.0, 20.0), proximity: 0.0 };
        r.halfway = Some(halfway);
        let credited = arrival.score(&cx, &r);
        let expected = -(2.4 + arrival.time_to_go(&halfway.state, &goal) - arrival.reference) / 5.0;
        assert!(credited > from_end, "{credited} against {from_end}");
        assert!((credited - expected).abs() < 1e-12, "{credited} against {expected}");
        // Cut short, it would have met an obstacle: its halfway earns nothing.
        r.cut = true;
        let mut uncredited = r;
        uncredited.halfway = None;
        assert_eq!(arrival.score(&cx, &r), arrival.score(&cx, &uncredited));
        // Waiting makes no ground: staying put for the horizon is charged the whole of it.
        let still = rollout_ending_at(0.0, 0.0, 0.0);
        let mut wait = still;
        wait.halfway = Some(Waypoint { t: 2.4, state, proximity: 0.0 });
        assert_eq!(arrival.score(&cx, &wait), arrival.score(&cx, &still));
        // A heading-held vehicle keeps its end-state estimate.
        let mut held = Arrival::new(arrival.navigation.clone(), response, false, 5.0);
        held.prepare(&cx);
        let mut plain = r;
        plain.cut = false;
        let mut none = plain;
        none.halfway = None;
        assert_eq!(held.score(&cx, &plain), held.score(&cx, &none));
    }

    #[test]
    fn flying_backward_the_vehicle_must_stop_before_it_flies_on() {
        use crate::envelope::EnvelopeReading;
        use crate::vehicle::{Vehicle, Velocity};
        use crate::world::{Bounds, ClearanceField, World};
        // A vehicle that may fly backward, pointing at its target 100 m ahead over open ground.
        let v = Vehicle { vx_min: -3.0, ..Vehicle::default() };
        let bounds = Bounds { min: [-20.0, -20.0], max: [120.0, 20.0] };
        let field = ClearanceField::build(&World::new(vec![], Some(bounds)), 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, [100.0, 0.0], v.reach(), 0.0, 1.0, 1_000_000);
        let arrival = Arrival::new(Arc::new(nav), Response::new(&v, 0.2, EnvelopeReading::Coordinated), true, 5.0);
        let goal = Goal { position: [100.0, 0.0], radius: 1.0, then: None };
        let at = |vx: f64| {
            arrival.time_to_go(&State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::new(vx, 0.0, 0.0) }, &goal)
        };
        // Backing off at 2 m/s costs at least the 0.5 s it takes to stop (at 4 m/s^2).
        assert!(at(-2.0) >= at(0.0) + 2.0 / v.ax_max - 1e-9, "{} s backing off, {} s at rest", at(-2.0), at(0.0));
    }

    #[test]
    fn where_the_vehicle_itself_has_no_estimate_its_rollouts_are_still_ranked() {
        use crate::critics::tests::{context, rollout_ending_at};
        use crate::envelope::EnvelopeReading;
        use crate::world::{Bounds, ClearanceField, World};
        // Heading held north with its target 60 m behind it: from where it is, the path needs a
        // direction it cannot fly, so its own time to go is infinite. Two rollouts that end in
        // the target's disc, one sooner, must still be told apart.
        let (state, mut goal, vehicle) = context();
        goal.position = [-60.0, 0.0];
        let bounds = Bounds { min: [-80.0, -20.0], max: [20.0, 20.0] };
        let field = ClearanceField::build(&World::new(vec![], Some(bounds)), 10.0, 0.25, 1_000_000);
        let nav = CostToGo::build(&field, &bounds, goal.position, vehicle.reach(), 0.0, 1.0, 1_000_000);
        let mut arrival =
            Arrival::new(Arc::new(nav), Response::new(&vehicle, 0.2, EnvelopeReading::Coordinated), false, 5.0);
        assert!(arrival.time_to_go(&state, &goal).is_infinite());
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 60.0 };
        arrival.prepare(&cx);
        let arriving = |t: f64| {
            let mut r = rollout_ending_at(-57.0, 0.0, 0.0);
            r.arrival = Some(t);
            arrival.score(&cx, &r)
        };
        let mut values = [arriving(3.0), arriving(4.0)];
        arrival.normalise(&mut values, &[true, true]);
        assert_eq!(values[0], 1.0);
        assert!(values[1] > 0.0 && values[1] < 1.0, "{values:?}");
    }
}
