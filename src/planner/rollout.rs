//! Rollouts: a candidate command held over the prediction horizon through the vehicle's response
//! model, and the braking check that decides whether a candidate is admissible.

use crate::vehicle::{Command, Pose, Response, State, braking_distance_bound, turn_bound};
use crate::world::{ClearanceField, Outline, Traffic, World, pose_segment_clearance, segment_clearance, turn_between};

/// One step's end along a rollout: where the vehicle is, and the static (`still`) and moving
/// obstacles' lower bounds there (centre distances, m; see [`RolloutSetup::clearance`]).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub still: f64,
    pub moving: f64,
}

impl Sample {
    fn new(s: &State, still: f64, moving: f64) -> Self {
        Sample { x: s.x, y: s.y, heading: s.heading, still, moving }
    }
}

/// Clearance answers are refined to within this (m) where they matter.
const CLEARANCE_TOL: f64 = 0.05;
/// The finest refinement (m), where contact lies closer than `CLEARANCE_TOL` (see [`tolerance`]).
const FINEST_TOL: f64 = 1e-4;

/// The tolerance (m) to refine a clearance to when it can be no more than `near` (a sampled value, m,
/// centre to obstacle) for a footprint of `radius`: `CLEARANCE_TOL`, or half the footprint's room at
/// `near` where that is less. Refined to 5 cm when the vehicle stood 3 mm from the braking check's
/// edge, every segment out of there, even one leading straight away from the obstacle, came back as
/// touching: only turns on the spot were left, and the vehicle stayed there for good (S-passage,
/// non-holonomic, at rest 0.18 m from a post). The answer is a lower bound at any tolerance, so this
/// changes what is admitted, never what is safe.
fn tolerance(near: f64, radius: f64) -> f64 {
    CLEARANCE_TOL.min(0.5 * (near - radius)).max(FINEST_TOL)
}

/// Braking is given up on (inadmissible) after this long without coming to rest, s.
const MAX_BRAKING_TIME: f64 = 60.0;

/// Steps the braking check takes at most for one fallback: the vehicle's braking-time bound (or the
/// 60 s cap) in periods. The request caps count exactly this.
pub fn braking_steps(vehicle: &crate::vehicle::Vehicle, dt: f64) -> usize {
    (crate::vehicle::braking_time_bound(vehicle, dt).min(MAX_BRAKING_TIME) / dt).ceil() as usize + 1
}

/// Positions (m) from `from` until rest (or the most braking steps) holding `fallback`, one per
/// control period: the path a vehicle announces as its way to rest.
pub fn braking_positions(response: &Response, from: &Pose, fallback: &Command) -> Vec<(f64, f64)> {
    let mut pose = *from;
    let mut path = vec![(pose.state.x, pose.state.y)];
    for _ in 0..braking_steps(&response.vehicle, response.dt) {
        if pose.state.velocity.vx == 0.0 && pose.state.velocity.vy == 0.0 {
            break;
        }
        pose = response.step(&pose, fallback);
        path.push((pose.state.x, pose.state.y));
    }
    path
}

/// Where a target is and how close counts as reached.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// World position, m.
    pub position: [f64; 2],
    /// Reached when the vehicle's centre is within this distance, m (the paper's R_t).
    #[serde(default = "default_goal_radius")]
    pub radius: f64,
    /// What lies past this target when it is a waypoint the vehicle flies through (a route's, not
    /// its last): the planner then does not slow for it and prefers arriving lined up with the
    /// way on. Not on the wire (a request gives `route`).
    #[serde(skip)]
    pub then: Option<Then>,
}

/// The route past a waypoint flown through: the next waypoint, and the straight-line length of
/// the route beyond that one, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Then {
    pub next: [f64; 2],
    /// The next waypoint's radius, m.
    pub radius: f64,
    pub rest: f64,
}

fn default_goal_radius() -> f64 {
    5.0
}

/// Waypoint `k` of `route` as the planner's target: flown through, knowing the next waypoint and
/// the length beyond it, unless it is the last.
pub fn leg(route: &[Goal], k: usize) -> Goal {
    let length = |r: &[Goal]| r.windows(2).map(|w| w[0].distance(w[1].position[0], w[1].position[1])).sum();
    Goal {
        then: route.get(k + 1).map(|n| Then { next: n.position, radius: n.radius, rest: length(&route[k + 1..]) }),
        ..route[k]
    }
}

impl Goal {
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        self.distance_squared(x, y).sqrt()
    }
    pub fn distance_squared(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (self.position[0] - x, self.position[1] - y);
        dx * dx + dy * dy
    }
}

/// What the objective needs to know about one held command.
#[derive(Clone, Copy, Debug)]
pub struct Rollout {
    pub command: Command,
    /// State at the end of the horizon, or where the rollout entered the goal radius, or the last one
    /// before a contact (see `evaluate`).
    pub end: State,
    /// Time of `end` from the start, s.
    pub duration: f64,
    /// State after one control period: where the braking check starts.
    pub first: Pose,
    /// The first control period's segment keeps the footprint clear, by the same test the braking
    /// check applies to each of its segments (so a fallback found safe stays safe next cycle).
    pub first_clear: bool,
    /// Smallest footprint clearance along the rollout, m (a lower bound; negative = contact). Refined
    /// only up to the setup's `enough`: above it, it may be anywhere between `enough` and the truth.
    pub min_clearance: f64,
    /// Smallest escape clearance along the rollout, m (see [`Escape`]); the plain smallest clearance
    /// when the setup has no escape model.
    pub escape_clearance: f64,
    /// Time (s) at which the rollout entered the goal radius, if it did.
    pub arrival: Option<f64>,
    /// Seconds flown close to obstacles, weighted by how close (see [`Escape::closeness`]): what the
    /// rollout's own path costs on top of its duration, in the navigation function's terms. 0 when
    /// the setup has no escape model.
    pub proximity: f64,
    /// The rollout straightens out after its hold (see [`Straighten`]).
    pub straightened: bool,
    /// It ended before the horizon, where it would have touched an obstacle.
    pub cut: bool,
    /// Where it was after half the horizon's steps (rounded down), if it got that far: where the
    /// arrival estimate may take the vehicle off it (`critics::arrival`).
    pub halfway: Option<Waypoint>,
}

/// A state along a rollout, with what the rollout had cost by then.
#[derive(Clone, Copy, Debug)]
pub struct Waypoint {
    /// Time from the start, s.
    pub t: f64,
    pub state: State,
    /// [`Rollout::proximity`] up to here, s.
    pub proximity: f64,
}

/// Everything a rollout needs that does not change between candidates of one cycle.
pub struct RolloutSetup<'a> {
    pub response: &'a Response,
    pub field: &'a ClearanceField,
    pub goal: &'a Goal,
    pub steps: usize,
    /// Clearances at or above this (m, footprint to surface) are not refined: no term looks farther.
    pub enough: f64,
    /// End the rollout where it enters the goal radius (the flight would end there).
    pub stop_at_goal: bool,
    /// How clearance later in the rollout is discounted, if it is.
    pub escape: Option<Escape>,
    /// The ways to rest the braking check tries (`window::fallbacks`).
    pub fallbacks: &'a [Command],
    /// Moving obstacles, checked exactly where they will be at each time along the rollout.
    pub traffic: &'a Traffic,
    /// The fastest of them, m/s ([`Traffic::top_speed`], once a cycle rather than per rollout).
    pub traffic_speed: f64,
    /// Time (s, on the traffic's clock) of the cycle's starting state.
    pub t0: f64,
    /// Where a rollout stops holding its command, if it does (see [`Straighten`]).
    pub straighten: Option<Straighten>,
    /// Seconds a way to rest must leave its rest point clear of every moving obstacle, as
    /// predicted, after the vehicle comes to rest there (0: only the braking itself counts). See
    /// [`can_brake`](Self::can_brake).
    pub refuge: f64,
}

/// A rollout holds its command for `after` steps and then straightens out: turn rate to zero and,
/// unless `keep_lateral`, lateral speed to zero, at the same forward speed. A command held for the
/// whole horizon can only say "turn for five seconds": a vehicle that needs to swing 20 degrees
/// round a tree, or sidestep a metre, and then fly on, had no candidate that did that, and the
/// planner slowed down and squeezed past instead. The flight still flies only the first period of
/// the choice; the tail changes what the terms see of what comes after. Fallbacks keep their
/// command: their rollout is their braking path.
#[derive(Clone, Copy, Debug)]
pub struct Straighten {
    pub after: usize,
    /// Holonomic flight steers with its lateral speed alone: it keeps it.
    pub keep_lateral: bool,
}

/// The command a rollout of `command` with `tail` (see [`RolloutSetup::tail`]) holds during step
/// `k` (1-based): the command itself, then the tail after its step count.
#[inline]
pub fn held_at(command: &Command, tail: Option<(usize, Command)>, k: usize) -> Command {
    match tail {
        Some((after, t)) if k > after => t,
        _ => *command,
    }
}

/// Escape clearance: an obstacle met late in a held-command rollout matters less than one met soon,
/// because the planner replans every control period and can swerve meanwhile. At time t the clearance
/// c(t) counts as c(t) + a (t - t0)^2 / 2: what a lateral escape at acceleration `a` would add, begun
/// after the first control period (which is flown for sure) plus the time the vehicle's lags take to
/// respond (`t0`). Safety does not rest on it: the braking check does.
#[derive(Clone, Copy, Debug)]
pub struct Escape {
    /// m/s^2 (`scaling::escape_acceleration`).
    pub acceleration: f64,
    /// s: when the escape starts to tell (the first control period plus the response lag).
    pub after: f64,
    /// m: escape clearances beyond this are not refined (the term saturates there).
    pub reach: f64,
}

impl Escape {
    #[inline]
    fn bonus(&self, t: f64) -> f64 {
        let late = (t - self.after).max(0.0);
        0.5 * self.acceleration * late * late
    }

    /// How much a second at escape clearance `c` (m) costs on top of itself: (1 - c / reach)^2
    /// inside `reach`, 0 beyond it. The navigation function charges each metre within the same reach
    /// of an obstacle by the same weight (`CostToGo::build`), so the rollout's own path and the path
    /// after it are priced alike; before this, two rollouts that ended alike cost the same whether
    /// they passed a tree at 0.2 m or at 3 m.
    #[inline]
    pub fn closeness(&self, c: f64) -> f64 {
        let inside = (1.0 - c / self.reach).max(0.0);
        inside * inside
    }
}

impl RolloutSetup<'_> {
    /// Hold `command` from `start` for the horizon. `record` receives every predicted state;
    /// `scratch` is reused between calls to keep the hot loop off the allocator.
    ///
    /// The smallest clearance is found by branch and bound: the field at every step's end gives an
    /// upper bound of the minimum, and only segments whose Lipschitz lower bound falls below it are
    /// bisected, so the refinement costs a few lookups at the closest approach instead of many on every
    /// segment.
    pub fn run(
        &self,
        start: &Pose,
        start_lb: f64,
        command: &Command,
        scratch: &mut Vec<Sample>,
        record: impl FnMut(&State),
    ) -> Rollout {
        self.run_tailed(start, start_lb, command, self.tail(command), scratch, record)
    }

    /// [`run`](Self::run) with an explicit tail (`None`: the command held throughout).
    pub fn run_tailed(
        &self,
        start: &Pose,
        start_lb: f64,
        command: &Command,
        tail: Option<(usize, Command)>,
        scratch: &mut Vec<Sample>,
        record: impl FnMut(&State),
    ) -> Rollout {
        let mut pose = *start;
        let mut r = self.evaluate(start, start_lb, command, scratch, record, |k| {
            pose = self.response.step(&pose, &held_at(command, tail, k));
            pose
        });
        r.straightened = tail.is_some();
        r
    }

    /// After how many steps `command`'s rollout switches to which command, if it does.
    pub fn tail(&self, command: &Command) -> Option<(usize, Command)> {
        let s = self.straighten?;
        if self.fallbacks.contains(command) {
            return None;
        }
        Some((s.after, Command { vx: command.vx, vy: if s.keep_lateral { command.vy } else { 0.0 }, omega: 0.0 }))
    }

    /// [`run`](Self::run) with the states supplied by `next(k)` (the pose after step `k`, 1-based):
    /// the planner feeds it from tables shared between candidates (see `fan`).
    pub fn evaluate(
        &self,
        start: &Pose,
        start_lb: f64,
        command: &Command,
        scratch: &mut Vec<Sample>,
        mut record: impl FnMut(&State),
        mut next_pose: impl FnMut(usize) -> Pose,
    ) -> Rollout {
        let radius = self.response.vehicle.keep_out();
        let turn_reach = self.turn_reach();
        let mut pose = *start;
        let mut first = *start;
        let mut arrival = None;
        let cap = self.enough + radius;
        // Smallest centre distance at a step end so far: an upper bound of the rollout's minimum.
        let mut best = start_lb;
        // The last looked-up distance and the path flown since: by the Lipschitz bound, no lookup is
        // needed while `anchor - flown` stays above the smallest distance seen so far (it cannot
        // lower the minimum) or above `cap` (where every term is saturated anyway).
        let (mut anchor, mut flown) = (start_lb, 0.0);
        // Smallest escape clearance (centre distance plus bonus) at a step end so far, and where it
        // stops mattering.
        let mut escape_best = f64::INFINITY;
        let mut proximity = 0.0;
        let mut duration = 0.0;
        let mut first_clear = false;
        let mut cut = false;
        let mut halfway = None;
        let escape_cap = self.escape.map_or(f64::NEG_INFINITY, |e| e.reach + radius);
        // The same skipping for the moving obstacles: the distance to one shrinks per step by at
        // most the vehicle's path plus the fastest obstacle's.
        let closing = self.traffic_speed * self.response.dt;
        let (mut moving_anchor, mut moving_flown) = (self.traffic.distance(start.state.x, start.state.y, self.t0), 0.0);
        best = best.min(moving_anchor);
        scratch.clear();
        scratch.push(Sample::new(&start.state, start_lb, moving_anchor));
        let mut heading = start.state.heading;
        for k in 1..=self.steps {
            let next = next_pose(k);
            let v = &next.state.velocity;
            flown += (v.vx.abs() + v.vy.abs()) * self.response.dt;
            if turn_reach > 0.0 {
                // An outline's points move by its reach times the turn as well.
                flown += turn_reach * turn_between(heading, next.state.heading).abs();
                heading = next.state.heading;
            }
            let bonus = self.escape.map_or(0.0, |e| e.bonus(k as f64 * self.response.dt));
            let guess = anchor - flown;
            // Within the escape reach every step is looked up: the proximity charge needs its value.
            let here = if guess > best.min(cap) && guess + bonus >= escape_cap {
                guess
            } else {
                (anchor, flown) = (self.clearance(&next.state), 0.0);
                anchor
            };
            let (still, moving) = if self.traffic.is_empty() {
                (here, f64::INFINITY)
            } else {
                moving_flown += (v.vx.abs() + v.vy.abs()) * self.response.dt + closing;
                let guess = moving_anchor - moving_flown;
                if guess > best.min(cap) && guess >= escape_cap {
                    (here, guess)
                } else {
                    (moving_anchor, moving_flown) =
                        (self.traffic.distance(next.state.x, next.state.y, self.time(k)), 0.0);
                    (here, moving_anchor)
                }
            };
            let here = still.min(moving);
            if here <= radius && k >= 2 && self.escape.is_some() {
                // A held command that meets an obstacle after the first control period is never
                // flown that far: the planner replans every period (and the braking check keeps
                // that possible). The rollout ends before the contact, scored by where it got to,
                // and its escape clearance counts the contact (zero clearance plus the escape
                // bonus of that time). Before this, every command that hit anything within 5 s was
                // dropped, which kept a fast aircraft in a forest below half its top speed.
                // A moving obstacle's contact gets no escape bonus: it closes on the vehicle by its
                // own motion too, so waiting to side-step later is not the way out it is for a
                // still one (a vehicle at rest, counting on it, was run down).
                let escape =
                    if moving <= radius { radius } else { self.sidestep(&next.state, bonus).min(radius + bonus) };
                escape_best = escape_best.min(escape);
                cut = true;
                break;
            }
            duration = k as f64 * self.response.dt;
            scratch.push(Sample::new(&next.state, still, moving));
            best = best.min(here);
            // Near a moving obstacle the clearance counts as it is, without the escape bonus.
            let escape_here = (still + bonus).min(moving);
            escape_best = escape_best.min(escape_here);
            if let Some(e) = &self.escape {
                proximity += self.response.dt * e.closeness(escape_here - radius);
            }

            record(&next.state);
            if k == self.steps / 2 && k >= 2 {
                halfway = Some(Waypoint { t: duration, state: next.state, proximity });
            }
            if k == 1 {
                first = next;
                first_clear =
                    self.segment_clear(&start.state, &next.state, self.t0, start_lb, self.clearance(&next.state));
            }
            pose = next;
            if here <= radius {
                cut = true;
                break;
            }
            if self.goal.distance_squared(next.state.x, next.state.y) <= self.goal.radius * self.goal.radius {
                arrival = Some(k as f64 * self.response.dt);
                if self.stop_at_goal {
                    break;
                }
            }
        }
        // No refinement can go above the smallest sampled value (`target`); a segment is bisected
        // only if its Lipschitz bound could lie more than the tolerance below it. Every number
        // folded into `low` is a lower bound, so the answer stays one, within the tolerance.
        let target = best.min(cap);
        let mut low = target;
        let tol = tolerance(target, radius);
        if best > radius {
            for w in scratch.windows(2) {
                let (a, b) = (&w[0], &w[1]);
                let (da, db) = (a.still, b.still);
                let len2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
                let turn = turn_reach * turn_between(a.heading, b.heading).abs();
                // Most segments are clearly above the target: (da + db - len) / 2 >= target, tested
                // without a square root; they cannot change `low`.
                let spare = da + db - 2.0 * target - turn;
                if da.min(db) >= target && spare >= 0.0 && spare * spare >= len2 {
                    continue;
                }
                let cheap = da.min(db).min(0.5 * (da + db - len2.sqrt() - turn));
                let seg = if cheap >= target - tol { cheap } else { self.segment_clearance(a, b, target - tol, tol) };
                low = low.min(seg);
                if low <= radius {
                    break;
                }
            }
            // The moving obstacles, segment by segment in each one's own frame (see `world::traffic`).
            // A segment is skipped when its Lipschitz bound, with the obstacle's own motion added to
            // its length, cannot lie below the target.
            if !self.traffic.is_empty() && low > radius {
                for (i, w) in scratch.windows(2).enumerate() {
                    let (Sample { x: ax, y: ay, moving: da, .. }, Sample { x: bx, y: by, moving: db, .. }) =
                        (w[0], w[1]);
                    let (a, b) = ((ax, ay), (bx, by));
                    // da, db >= T and (da + db - len - closing) / 2 >= T, without a square root.
                    let floor = target - tol;
                    let spare = da + db - 2.0 * floor - closing;
                    if da.min(db) >= floor
                        && spare >= 0.0
                        && spare * spare >= (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
                    {
                        continue;
                    }
                    low = low.min(self.traffic.segment_clearance(
                        a,
                        self.time(i),
                        b,
                        self.time(i + 1),
                        target - tol,
                        tol,
                    ));
                    if low <= radius {
                        break;
                    }
                }
            }
        } else {
            low = best;
        }
        let escape_clearance = if self.escape.is_some() { escape_best.min(escape_cap) - radius } else { low - radius };
        Rollout {
            command: *command,
            end: pose.state,
            duration,
            first,
            first_clear,
            min_clearance: low - radius,
            escape_clearance,
            arrival,
            proximity,
            straightened: false,
            cut,
            halfway,
        }
    }

    /// Centre distance (m) the vehicle would have at `s`'s position had it escaped sideways by `by`
    /// metres, to whichever side of its course is clearer. A sidestep clears a post but not a wall
    /// across the course: counting the full escape bonus at every contact sent a vehicle at a wall
    /// at full speed until braking was all that was left, and it stopped pressed against it.
    fn sidestep(&self, s: &State, by: f64) -> f64 {
        let v = &s.velocity;
        let (sin, cos) = s.heading.sin_cos();
        let (north, east) = (v.vx * cos - v.vy * sin, v.vx * sin + v.vy * cos);
        let speed = north.hypot(east);
        if speed < 1e-9 {
            return f64::INFINITY;
        }
        let (nx, ny) = (-east / speed * by, north / speed * by);
        self.field.lower_bound(s.x + nx, s.y + ny).max(self.field.lower_bound(s.x - nx, s.y - ny))
    }

    /// Time (s, on the traffic's clock) after `k` control periods of this cycle.
    #[inline]
    fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.response.dt
    }

    /// Does the footprint stay clear along the straight segment flown from `a` at time `ta` to `b` one
    /// control period later (with static lower bounds `da`, `db` at its ends)? One test for the
    /// braking check and a rollout's first period.
    fn segment_clear(&self, sa: &State, sb: &State, ta: f64, da: f64, db: f64) -> bool {
        let radius = self.response.vehicle.keep_out();
        let (a, b) = ((sa.x, sa.y), (sb.x, sb.y));
        da > radius
            && db > radius
            && self.segment_clearance(
                &Sample::new(sa, da, 0.0),
                &Sample::new(sb, db, 0.0),
                radius + 1e-6,
                tolerance(da.min(db), radius),
            ) > radius
            && (self.traffic.is_empty()
                || self.traffic.segment_clearance(a, ta, b, ta + self.response.dt, radius + 1e-6, CLEARANCE_TOL)
                    > radius)
    }

    /// The static obstacles' lower bound (m, as [`clearance`](Self::clearance)) along the segment
    /// from `a` to `b`, refined to `tol` or until it is at least `enough`.
    fn segment_clearance(&self, a: &Sample, b: &Sample, enough: f64, tol: f64) -> f64 {
        let turn_reach = self.turn_reach();
        if turn_reach > 0.0 {
            let lb = |x: f64, y: f64, heading: f64| self.clearance_at(x, y, heading);
            pose_segment_clearance(
                &lb,
                (a.x, a.y, a.heading),
                (b.x, b.y, b.heading),
                a.still,
                b.still,
                turn_reach,
                enough,
                tol,
            )
        } else {
            let lb = |x: f64, y: f64| self.field.lower_bound(x, y);
            segment_clearance(&lb, (a.x, a.y), (b.x, b.y), a.still, b.still, enough, tol)
        }
    }

    /// The vehicle's outline and the world to measure it against, when it has one and the field
    /// keeps its world (without, the disc of `radius` that holds the outline is measured: sound,
    /// only more cautious).
    fn outline(&self) -> Option<(&Outline, &World)> {
        Some((self.response.vehicle.footprint.as_ref()?, self.field.world()?))
    }

    /// How far (m) a point of the footprint moves per radian the vehicle turns: its outline's reach,
    /// 0 for a disc (turning moves none of it off itself).
    fn turn_reach(&self) -> f64 {
        self.outline().map_or(0.0, |(o, _)| o.reach())
    }

    /// A lower bound (m) of the footprint's clearance at `s` plus the keep-out radius: what every
    /// check compares with [`Vehicle::keep_out`](crate::vehicle::Vehicle::keep_out). For a disc, the
    /// field's lower bound of the centre's distance. For an outline near contact, the exact
    /// distance of the outline placed at `s`'s pose, plus the radius of the disc about its origin
    /// that holds it (never below the centre's distance, as the outline lies inside that disc).
    /// Both are 1-Lipschitz in position; the outline's moves by its reach per radian of turn.
    pub fn clearance(&self, s: &State) -> f64 {
        self.clearance_at(s.x, s.y, s.heading)
    }

    fn clearance_at(&self, x: f64, y: f64, heading: f64) -> f64 {
        let d = self.field.lower_bound(x, y);
        let Some((outline, world)) = self.outline() else { return d };
        // Beyond this band the disc's answer is within the outline's own room (reach - inner) and
        // the field's slack of the outline's: near enough to the truth for scoring, and safe.
        let keep_out = self.response.vehicle.keep_out();
        let band = outline.reach() - outline.inner() + 2.0 * self.field.slack() + CLEARANCE_TOL;
        if d >= keep_out + band {
            return d;
        }
        let cap = keep_out + band - outline.reach();
        // Where the discs that cover the outline are each that far from everything, the exact
        // measure could only answer `cap`: it is skipped.
        if outline.cover_clearance(self.field, x, y, heading) >= cap {
            return d.max(outline.reach() + cap);
        }
        d.max(outline.reach() + world.outline_distance(outline, x, y, heading, cap))
    }

    /// Is the first control period of `rollout`, flown from `start` (static lower bound `start_lb`),
    /// clear? The test behind [`Rollout::first_clear`], for a setup other than the one that rolled it
    /// out (the planner's evasion asks it of the still obstacles alone).
    pub fn first_period_clear(&self, start: &Pose, start_lb: f64, rollout: &Rollout) -> bool {
        let b = &rollout.first.state;
        self.segment_clear(&start.state, b, self.t0, start_lb, self.clearance(b))
    }

    /// Does no moving obstacle, as predicted, come over the footprint at rest at `p` from time `t`
    /// (s) through the refuge? Distances below `enough` (m) are refined.
    pub fn sheltered(&self, p: (f64, f64), t: f64, enough: f64) -> bool {
        let radius = self.response.vehicle.keep_out();
        self.traffic
            .movers
            .iter()
            .all(|m| m.segment_clearance(p, t, p, t + self.refuge, enough, CLEARANCE_TOL) > radius)
    }

    /// Can the vehicle, from `from` (where it is one control period into the cycle), come to rest by
    /// one of the fallbacks without its footprint touching anything, static or moving as predicted?
    pub fn can_stop(&self, from: &Pose) -> bool {
        self.fallbacks.iter().any(|f| self.can_brake(from, self.time(1), f))
    }

    /// Positions (m) from `from` to rest along the first fallback the braking check accepts from
    /// there (straight braking if none does): what a fleet's vehicle announces after its first period.
    pub fn braking_path(&self, from: &Pose) -> Vec<(f64, f64)> {
        let fallback = self
            .fallbacks
            .iter()
            .find(|f| self.can_brake(from, self.time(1), f))
            .copied()
            .unwrap_or(crate::vehicle::Velocity::ZERO);
        braking_positions(self.response, from, &fallback)
    }

    /// Can the vehicle, from `from`, holding `fallback` (a command with no translation), come to
    /// translational rest without its footprint touching anything? Exact for the response model (it
    /// is the model, stepped), with an early "yes" once the clearance exceeds a bound on the remaining
    /// braking distance (a bound on path length, so it holds for a curved path too). At rest a disc
    /// may still turn on the spot, which touches nothing; an outline is at rest only once its turn
    /// rate is zero too, and its early "yes" adds its reach times a bound on the turn still to come.
    ///
    /// Moving obstacles are checked where they are at each step's time, until the vehicle is at rest;
    /// what a moving obstacle does to a vehicle at rest is beyond any braking (passive safety). The
    /// early "yes" then also needs the nearest one farther than it can come while the vehicle brakes.
    pub fn can_brake(&self, from: &Pose, t_from: f64, fallback: &Command) -> bool {
        let radius = self.response.vehicle.keep_out();
        let field = self.field;
        let max_steps = braking_steps(&self.response.vehicle, self.response.dt);
        let turn_reach = self.turn_reach();
        let mut pose = *from;
        let mut here = self.clearance(&pose.state);
        // How far a moving obstacle can come while the vehicle brakes and then waits out the
        // refuge, at most.
        let refuge = if self.traffic.movers.is_empty() { 0.0 } else { self.refuge };
        let closing = self.traffic_speed
            * (crate::vehicle::braking_time_bound(&self.response.vehicle, self.response.dt) + refuge);
        for step in 0..max_steps {
            if here - radius <= 0.0 {
                return false;
            }
            let t = t_from + step as f64 * self.response.dt;
            let v = &pose.state.velocity;
            // The early "yes" keeps twice the field's slack (and the tolerance) in hand: the lower
            // bounds along the rest of the path are then above the footprint too, so the braking
            // check from any later point of this path says "yes" again and the induction holds.
            let spare = 2.0 * field.slack() + CLEARANCE_TOL;
            let braking = braking_distance_bound(&self.response.vehicle, v, self.response.dt)
                + if turn_reach > 0.0 {
                    turn_reach * turn_bound(&self.response.vehicle, v.omega, self.response.dt)
                } else {
                    0.0
                };
            let traffic_clear = || {
                self.traffic.is_empty()
                    || self.traffic.distance(pose.state.x, pose.state.y, t) - radius > braking + closing + spare
            };
            // Another vehicle's announced path is its way to rest, fixed: where this one comes to
            // rest must stay off all of it that is still to come, or that vehicle, braking along
            // it, would drive into this one (the fleet's induction needs both at rest, apart).
            let off_paths = |reach: f64| {
                self.traffic.announced.is_empty()
                    || self.traffic.rest_clearance(pose.state.x, pose.state.y, t) - radius > reach
            };
            // An outline must stop turning too: turning on at rest would sweep it round.
            if v.vx == 0.0 && v.vy == 0.0 && (turn_reach == 0.0 || v.omega == 0.0) {
                // At rest: a moving obstacle that then runs into the vehicle is beyond braking, but
                // a rest point one is predicted to cross within the refuge is no refuge.
                let sheltered = refuge == 0.0 || self.sheltered((pose.state.x, pose.state.y), t, radius + spare);
                return off_paths(0.0) && sheltered;
            }
            if here - radius > braking + spare && traffic_clear() && off_paths(braking + spare) {
                return true;
            }
            let next = self.response.step(&pose, fallback);
            let there = self.clearance(&next.state);
            if !self.segment_clear(&pose.state, &next.state, t, here, there) {
                return false;
            }
            pose = next;
            here = there;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::EnvelopeReading;
    use crate::vehicle::{Vehicle, Velocity};
    use crate::world::{Obstacle, ObstacleShape, World};

    /// A 5 s horizon at 0.2 s with an escape model and the one fallback of stopping.
    fn setup_for<'a>(
        response: &'a Response,
        field: &'a ClearanceField,
        goal: &'a Goal,
        traffic: &'a Traffic,
        straighten: Option<Straighten>,
    ) -> RolloutSetup<'a> {
        RolloutSetup {
            response,
            field,
            goal,
            steps: 25,
            enough: 0.1,
            stop_at_goal: true,
            escape: Some(Escape { acceleration: 3.5, after: 0.7, reach: 4.0 }),
            fallbacks: &[Velocity::ZERO],
            traffic,
            traffic_speed: traffic.top_speed(),
            t0: 0.0,
            straighten,
            refuge: 0.0,
        }
    }

    /// Escape clearance (m) of holding 15 m/s north from (0, 0) toward an obstacle 40 m ahead.
    fn escape_clearance_toward(obstacle: ObstacleShape) -> f64 {
        let world = World::new(vec![Obstacle::new(obstacle).unwrap()], None);
        let field = ClearanceField::build(&world, 20.0, 0.25, 1_000_000);
        let vehicle = Vehicle::default();
        let response = Response::new(&vehicle, 0.2, EnvelopeReading::Coordinated);
        let goal = Goal { position: [500.0, 0.0], radius: 5.0, then: None };
        let traffic = Traffic::default();
        let setup = setup_for(&response, &field, &goal, &traffic, None);
        let start = Pose::new(State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::new(15.0, 0.0, 0.0) });
        let command = Velocity::new(15.0, 0.0, 0.0);
        let r = setup.run(&start, field.lower_bound(0.0, 0.0), &command, &mut Vec::new(), |_| {});
        assert!(r.duration < 3.0, "the rollout ends before the contact, {} s", r.duration);
        r.escape_clearance
    }

    #[test]
    fn a_sidestep_clears_a_post_but_not_a_wall() {
        // Met after about 2.5 s, when the escape bonus is about 0.5 * 3.5 * 1.8^2 = 5.7 m: that far
        // to the side of a 1 m post is several metres clear; beside a 200 m wall it is not (counting
        // the bonus alone gave both the term's full reach of 4 m).
        let post = escape_clearance_toward(ObstacleShape::Circle { center: [40.0, 0.0], radius: 1.0 });
        let wall = escape_clearance_toward(ObstacleShape::Rectangle {
            center: [41.0, 0.0],
            size: [2.0, 200.0],
            rotation: 0.0,
        });
        assert!(post > 3.0, "post: {post}");
        assert!(wall < 0.5, "wall: {wall}");
    }

    #[test]
    fn a_straightening_rollout_turns_for_its_hold_then_flies_straight_and_flying_close_costs_time() {
        // A post whose edge is 2 m west of the line 8 m ahead; turning at 10 deg/s from 10 m/s north.
        let post = ObstacleShape::Circle { center: [8.0, -2.5], radius: 0.5 };
        let world = World::new(vec![Obstacle::new(post).unwrap()], None);
        let field = ClearanceField::build(&world, 20.0, 0.25, 1_000_000);
        let vehicle = Vehicle::default();
        let response = Response::new(&vehicle, 0.2, EnvelopeReading::Coordinated);
        let goal = Goal { position: [500.0, 0.0], radius: 5.0, then: None };
        let traffic = Traffic::default();
        let setup = setup_for(&response, &field, &goal, &traffic, Some(Straighten { after: 5, keep_lateral: false }));
        let start = Pose::new(State { x: 0.0, y: 0.0, heading: 0.0, velocity: Velocity::new(10.0, 0.0, 0.0) });
        let turn = Velocity::new(10.0, 1.0, 10f64.to_radians());
        let (after, tail) = setup.tail(&turn).unwrap();
        assert_eq!((after, tail), (5, Velocity::new(10.0, 0.0, 0.0)));
        assert_eq!(setup.tail(&Velocity::ZERO), None, "a fallback keeps its command");
        let mut states = Vec::new();
        let held = setup.run_tailed(&start, field.lower_bound(0.0, 0.0), &turn, None, &mut Vec::new(), |_| {});
        let straight =
            setup.run_tailed(&start, field.lower_bound(0.0, 0.0), &turn, Some((after, tail)), &mut Vec::new(), |s| {
                states.push(*s)
            });
        assert!(straight.straightened && !held.straightened);
        // The same first second, then the turn rate decays to nothing and the heading settles.
        let turned_by_the_hold = states[4].heading;
        let end = &states.last().unwrap();
        assert!(end.velocity.omega.abs() < 1e-3 && end.velocity.vy.abs() < 0.1, "{:?}", end.velocity);
        assert!(
            end.heading < 3.0 * turned_by_the_hold && held.end.heading > 2.0 * end.heading,
            "{} {}",
            end.heading,
            held.end.heading
        );
        // Straight on past the post, 0.5 m clear within the first second (before an escape could
        // tell), costs proximity; the same with the post far away costs none.
        let ahead = setup.run_tailed(
            &start,
            field.lower_bound(0.0, 0.0),
            &Velocity::new(10.0, 0.0, 0.0),
            None,
            &mut Vec::new(),
            |_| {},
        );
        assert!(ahead.min_clearance > 0.0 && ahead.proximity > 0.1, "{} {}", ahead.min_clearance, ahead.proximity);
        let distant =
            World::new(vec![Obstacle::new(ObstacleShape::Circle { center: [8.0, -40.0], radius: 0.5 }).unwrap()], None);
        let distant = ClearanceField::build(&distant, 20.0, 0.25, 1_000_000);
        let far = RolloutSetup { field: &distant, ..setup };
        let clear =
            far.run(&start, distant.lower_bound(0.0, 0.0), &Velocity::new(10.0, 0.0, 0.0), &mut Vec::new(), |_| {});
        assert_eq!(clear.proximity, 0.0, "nothing near, nothing charged");
    }

    #[test]
    fn a_vehicle_at_the_braking_checks_edge_can_still_fly_away() {
        // At rest where the field's lower bound leaves the footprint 3 mm, heading 75 degrees off
        // straight away from a post (so the clearance grows slowly): flying on is clear (it was not
        // while clearances were refined to 5 cm everywhere), flying at the post is not.
        let post = ObstacleShape::Circle { center: [0.0, 0.0], radius: 1.0 };
        let world = World::new(vec![Obstacle::new(post).unwrap()], None);
        let field = ClearanceField::build(&world, 20.0, 0.25, 1_000_000);
        let vehicle = Vehicle::default();
        let response = Response::new(&vehicle, 0.2, EnvelopeReading::Coordinated);
        let goal = Goal { position: [-500.0, 0.0], radius: 5.0, then: None };
        let traffic = Traffic::default();
        let setup = setup_for(&response, &field, &goal, &traffic, None);
        // Where, south of the post, the lower bound is the footprint's radius plus 3 mm.
        let (mut near, mut far) = (-1.0, -10.0);
        for _ in 0..60 {
            let mid = 0.5 * (near + far);
            if field.lower_bound(mid, 0.0) - vehicle.reach() > 0.003 { far = mid } else { near = mid }
        }
        let x = far;
        let room = field.lower_bound(x, 0.0) - vehicle.reach();
        assert!(room > 0.0 && room < 0.004, "{room}");
        let fly = |heading: f64| {
            let start = Pose::new(State { x, y: 0.0, heading, velocity: Velocity::ZERO });
            let r =
                setup.run(&start, field.lower_bound(x, 0.0), &Velocity::new(1.0, 0.0, 0.0), &mut Vec::new(), |_| {});
            r.first_clear && r.min_clearance > 0.0 && setup.can_stop(&r.first)
        };
        assert!(fly(std::f64::consts::PI - 1.3) && fly(-std::f64::consts::PI + 1.3), "away from the post");
        assert!(!fly(0.0), "at the post");
    }
}
