//! Validation at the edge: every number finite and in range, every cost under the caps, start and goal
//! in free space. Each failure names the field by its dotted path and says what would be accepted.

use super::Limits;
use super::error::ApiError;
use super::types::{StateSpec, WorldSpec};
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::vehicle::{Response, Vehicle};
use crate::window::{self, Mode};
use crate::world::outline::orient;
use crate::world::{ObstacleShape, Traffic, World};

type Check = Result<(), ApiError>;

/// No physical quantity of this API comes near this magnitude (m, s, m/s, rad, ...).
const MAX_MAGNITUDE: f64 = 1.0e6;
/// Fastest vehicle the service plans for, m/s (three times the speed of sound: no VTOL aircraft).
const MAX_SPEED: f64 = 1000.0;
/// Widest keep-out margin, in footprint radii.
const MAX_MARGIN_RADII: f64 = 10.0;
/// Most rays of a simulated range sensor: a dense 2D lidar has a few thousand.
const MAX_SENSOR_RAYS: usize = 10_000;
/// Slowest response lag, s: a vehicle that takes longer to follow a command cannot be planned for
/// with a braking check that must finish, and a lag of 1e6 s made one cycle step for minutes.
const MAX_LAG: f64 = 60.0;

pub(crate) fn finite(field: &str, v: f64) -> Check {
    if v.is_finite() && v.abs() <= MAX_MAGNITUDE {
        Ok(())
    } else {
        Err(ApiError::invalid(
            field,
            format!("must be a finite number of magnitude at most {MAX_MAGNITUDE}, got {v:e}"),
        ))
    }
}

pub(crate) fn positive(field: &str, v: f64) -> Check {
    finite(field, v)?;
    if v > 0.0 { Ok(()) } else { Err(ApiError::invalid(field, format!("must be greater than 0, got {v}"))) }
}

fn non_negative(field: &str, v: f64) -> Check {
    finite(field, v)?;
    if v >= 0.0 { Ok(()) } else { Err(ApiError::invalid(field, format!("must be 0 or more, got {v}"))) }
}

pub(crate) fn point(field: &str, p: &[f64; 2]) -> Check {
    for (i, v) in p.iter().enumerate() {
        let f = format!("{field}.{i}");
        finite(&f, *v)?;
    }
    Ok(())
}

pub fn vehicle(v: &Vehicle) -> Check {
    positive("vehicle.vx_max", v.vx_max)?;
    finite("vehicle.vx_min", v.vx_min)?;
    if v.vx_min > 0.0 || v.vx_min < -v.vx_max {
        return Err(ApiError::invalid(
            "vehicle.vx_min",
            "must be between -vx_max and 0: the safety check needs a vehicle that can stop",
        ));
    }
    non_negative("vehicle.vy_max", v.vy_max)?;
    if let Some(top) = v.speed_max {
        positive("vehicle.speed_max", top)?;
        if top > MAX_SPEED {
            return Err(ApiError::too_large("vehicle.speed_max", format!("must be at most {MAX_SPEED} m/s")));
        }
        // The state-space model's lateral speed follows its bank through the closed loop: scaled
        // back to the norm, it would no longer be the state the loop holds.
        if v.model == crate::vehicle::ResponseModel::StateSpace {
            return Err(ApiError::invalid(
                "vehicle.speed_max",
                "is not built for model state_space: give vx_max and vy_max, or fly the lags",
            ));
        }
    }
    positive("vehicle.ax_max", v.ax_max)?;
    positive("vehicle.ay_max", v.ay_max)?;
    positive("vehicle.omega_max", v.omega_max)?;
    positive("vehicle.omega_dot_max", v.omega_dot_max)?;
    positive("vehicle.bank_max", v.bank_max)?;
    if v.bank_max >= std::f64::consts::FRAC_PI_2 {
        return Err(ApiError::invalid("vehicle.bank_max", "must be below pi/2 rad (90 degrees)"));
    }
    non_negative("vehicle.transition_speed", v.transition_speed)?;
    if v.transition_speed > v.vx_max {
        return Err(ApiError::invalid("vehicle.transition_speed", "must not exceed vehicle.vx_max"));
    }
    positive("vehicle.radius", v.radius)?;
    if let Some(o) = &v.footprint {
        footprint(o)?;
    }
    non_negative("vehicle.margin", v.margin)?;
    // A keep-out wider than this is no margin but another vehicle: it sizes the field's reach and
    // the navigation function's search from a pocket, whose cost grows with it.
    if v.margin > MAX_MARGIN_RADII * v.reach() {
        return Err(ApiError::too_large(
            "vehicle.margin",
            format!(
                "must be at most {MAX_MARGIN_RADII} footprint radii ({} m), got {} m",
                MAX_MARGIN_RADII * v.reach(),
                v.margin
            ),
        ));
    }
    if let Some(s) = &v.sensor {
        positive("vehicle.sensor.fov", s.fov)?;
        if s.fov > std::f64::consts::TAU + 1e-9 {
            return Err(ApiError::invalid(
                "vehicle.sensor.fov",
                format!("{} rad is more than all round (2 pi)", s.fov),
            ));
        }
        positive("vehicle.sensor.range", s.range)?;
        if s.rays == 0 || s.rays > MAX_SENSOR_RAYS {
            return Err(ApiError::invalid(
                "vehicle.sensor.rays",
                format!("must be 1 to {MAX_SENSOR_RAYS}, got {}", s.rays),
            ));
        }
    }
    for (name, speed) in [("vehicle.vx_max", v.vx_max), ("vehicle.vy_max", v.vy_max)] {
        if speed > MAX_SPEED {
            return Err(ApiError::too_large(name, format!("must be at most {MAX_SPEED} m/s")));
        }
    }
    for (name, tau) in [("vehicle.tau_x", v.tau_x), ("vehicle.tau_y", v.tau_y), ("vehicle.tau_omega", v.tau_omega)] {
        positive(name, tau)?;
        if tau > MAX_LAG {
            return Err(ApiError::too_large(name, format!("must be at most {MAX_LAG} s")));
        }
    }
    Ok(())
}

pub fn planner(p: &PlannerParams, v: &Vehicle, limits: &Limits) -> Check {
    if let Some(r) = p.speed_resolution {
        positive("planner.speed_resolution", r)?;
    }
    if let Some(r) = p.turn_rate_resolution {
        positive("planner.turn_rate_resolution", r)?;
    }
    let (speed_resolution, turn_rate_resolution) = (p.speed_resolution(v), p.turn_rate_resolution(v));
    for (name, w) in p.weights.iter() {
        non_negative(&format!("planner.weights.{name}"), w)?;
    }
    positive("planner.horizon", p.horizon)?;
    positive("planner.dt", p.dt)?;
    if p.dt > p.horizon {
        return Err(ApiError::invalid("planner.dt", "must not exceed planner.horizon"));
    }
    if p.dt < limits.min_dt || p.dt > limits.max_dt {
        return Err(ApiError::invalid(
            "planner.dt",
            format!("must be between {} s and {} s", limits.min_dt, limits.max_dt),
        ));
    }
    if p.horizon > limits.max_horizon {
        return Err(ApiError::too_large("planner.horizon", format!("must be at most {} s", limits.max_horizon)));
    }
    positive("planner.obstacle_influence", p.obstacle_influence)?;
    if let Some(c) = p.clearance_scale {
        positive("planner.clearance_scale", c)?;
    }
    if p.clearance_horizon(v) > limits.max_clearance_horizon {
        let field = format!("planner.{}", crate::objective::composition(p.objective).clearance_setting);
        return Err(ApiError::too_large(field, format!("must be at most {} m", limits.max_clearance_horizon)));
    }
    let steps_per_rollout = p.rollout_steps();
    if steps_per_rollout > limits.max_rollout_steps {
        return Err(ApiError::too_large(
            "planner.horizon",
            format!(
                "horizon / dt = {steps_per_rollout} rollout steps, over the cap of {}: shorten the horizon or raise dt",
                limits.max_rollout_steps
            ),
        ));
    }
    // Count the grid before building it: a tiny resolution must be refused, not enumerated.
    let window = window::window_bound(p.mode, v, p.resolution(v), p.window_time());
    let steps = |span: f64, res: f64| span / res + 1.0;
    let lateral = steps(2.0 * v.vy_max, speed_resolution);
    let turning = steps(2.0 * v.omega_max, turn_rate_resolution);
    let whole = match p.mode {
        Mode::Holonomic => steps(v.transition_speed - v.vx_min, speed_resolution) * lateral,
        Mode::Nonholonomic => steps(v.vx_max - v.vx_min, speed_resolution) * turning,
        Mode::Hybrid => steps(v.vx_max - v.vx_min, speed_resolution) * lateral * turning,
    };
    // The whole space is enumerated (exactly, to take the envelope's corners off) only when that
    // is cheap; a huge space with a narrow window is counted by the window's bound alone. An
    // omega_max of 1e6 rad/s once made validation itself enumerate 4e10 commands.
    let count = if whole > 50.0 * limits.max_candidates as f64 {
        whole.min(window) as usize
    } else {
        window::max_candidates(p.mode, &Response::new(v, p.dt, p.envelope), p.resolution(v), p.window_time())
    };
    if count > limits.max_candidates {
        return Err(ApiError::too_large(
            "planner.turn_rate_resolution",
            format!(
                "the {} search space has {count} candidates per cycle, over the cap of {}: coarsen planner.turn_rate_resolution or planner.speed_resolution",
                p.mode.name(),
                limits.max_candidates
            ),
        ));
    }
    // The work of one cycle, counted before it starts: every candidate's rollout, and in the worst
    // case the braking check of every fallback from every candidate (it runs in score order until
    // one passes, usually the first). The rollout tables hold at most one row per candidate step.
    let fallbacks = window::fallbacks(p.mode, v).len();
    let braking = crate::rollout::braking_steps(v, p.dt);
    let work = count as f64 * (steps_per_rollout as f64 + (fallbacks * braking) as f64);
    if work > limits.max_cycle_steps {
        return Err(ApiError::too_large(
            "planner.dt",
            format!(
                "one cycle would take up to {work:.3e} model steps ({count} candidates x ({steps_per_rollout} rollout + {fallbacks} x {braking} braking steps)), over the cap of {:.0e}: raise planner.dt, shorten planner.horizon or coarsen the resolutions",
                limits.max_cycle_steps
            ),
        ));
    }
    let rows = count as f64 * steps_per_rollout as f64;
    if rows > limits.max_table_rows {
        return Err(ApiError::too_large(
            "planner.turn_rate_resolution",
            format!(
                "the rollout tables would hold {rows:.3e} rows, over the cap of {:.0e}: coarsen the resolutions or raise planner.dt",
                limits.max_table_rows
            ),
        ));
    }
    Ok(())
}

/// Fastest an obstacle may move, m/s: above any aircraft that shares low airspace with a UAV.
pub const MAX_OBSTACLE_SPEED: f64 = 200.0;

pub fn world(w: &WorldSpec, limits: &Limits) -> Check {
    if w.obstacles.len() > limits.max_obstacles {
        return Err(ApiError::too_large(
            "world.obstacles",
            format!("{} obstacles, over the cap of {}", w.obstacles.len(), limits.max_obstacles),
        ));
    }
    if let Some(b) = &w.bounds {
        point("world.bounds.min", &b.min)?;
        point("world.bounds.max", &b.max)?;
        if b.min[0] >= b.max[0] || b.min[1] >= b.max[1] {
            return Err(ApiError::invalid("world.bounds", "min must be below max on both axes"));
        }
    }
    let moving = w.obstacles.iter().filter(|o| o.velocity.is_some()).count();
    if moving > limits.max_moving_obstacles {
        return Err(ApiError::too_large(
            "world.obstacles",
            format!("{moving} moving obstacles (with a velocity), over the cap of {}", limits.max_moving_obstacles),
        ));
    }
    sensed_caps(w, limits)?;
    for (i, o) in w.obstacles.iter().enumerate() {
        let f = format!("world.obstacles.{i}");
        if o.velocity.is_some() && o.shape.is_sensed() {
            return Err(ApiError::invalid(
                format!("{f}.velocity"),
                "only circles, rectangles and polygons may move: a grid, a scan or a point set is what a sensor saw at one moment; send the next one instead",
            ));
        }
        if let Some(v) = &o.velocity {
            finite(&format!("{f}.velocity.0"), v[0])?;
            finite(&format!("{f}.velocity.1"), v[1])?;
            if v[0].hypot(v[1]) > MAX_OBSTACLE_SPEED {
                return Err(ApiError::invalid(
                    format!("{f}.velocity"),
                    format!("faster than {MAX_OBSTACLE_SPEED} m/s"),
                ));
            }
        }
        match &o.shape {
            ObstacleShape::Circle { center, radius } => {
                point(&format!("{f}.center"), center)?;
                positive(&format!("{f}.radius"), *radius)?;
            }
            ObstacleShape::Rectangle { center, size, rotation } => {
                point(&format!("{f}.center"), center)?;
                positive(&format!("{f}.size.0"), size[0])?;
                positive(&format!("{f}.size.1"), size[1])?;
                finite(&format!("{f}.rotation"), *rotation)?;
            }
            ObstacleShape::Polygon { vertices, holes } => polygon(&f, vertices, holes, limits)?,
            ObstacleShape::OccupancyGrid { origin, resolution, width, height, data, occupied_threshold, .. } => {
                point(&format!("{f}.origin"), origin)?;
                positive(&format!("{f}.resolution"), *resolution)?;
                for (name, n) in [("width", width), ("height", height)] {
                    if *n == 0 {
                        return Err(ApiError::invalid(format!("{f}.{name}"), "must be at least 1"));
                    }
                }
                let cells = width.saturating_mul(*height);
                if data.0.len() != cells {
                    return Err(ApiError::invalid(
                        format!("{f}.data"),
                        format!("holds {} cells, not width * height = {width} * {height} = {cells}", data.0.len()),
                    ));
                }
                if let Some(k) = data.0.iter().position(|&v| !(-1..=100).contains(&v)) {
                    return Err(ApiError::invalid(
                        format!("{f}.data.{k}"),
                        format!("is {}: a cell holds 0-100 (occupancy) or -1 (unknown)", data.0[k]),
                    ));
                }
                if !(0..=100).contains(occupied_threshold) {
                    return Err(ApiError::invalid(
                        format!("{f}.occupied_threshold"),
                        format!("is {occupied_threshold}: must be 0-100"),
                    ));
                }
                let far = [origin[0] + *width as f64 * resolution, origin[1] + *height as f64 * resolution];
                point(&format!("{f}.origin"), &far).map_err(|_| {
                    ApiError::invalid(
                        format!("{f}.resolution"),
                        format!("the grid reaches {far:?}, beyond {MAX_MAGNITUDE:e} m"),
                    )
                })?;
                if let Some(b) = &w.bounds
                    && (origin[0] < b.min[0] || origin[1] < b.min[1] || far[0] > b.max[0] || far[1] > b.max[1])
                {
                    return Err(ApiError::invalid(
                        f,
                        format!(
                            "the grid covers {origin:?} to {far:?}, which overflows world.bounds ({:?} to {:?}): crop the grid or widen the bounds",
                            b.min, b.max
                        ),
                    ));
                }
            }
            ObstacleShape::Scan { origin, heading, angle_min, angle_increment, ranges, range_min, range_max } => {
                point(&format!("{f}.origin"), origin)?;
                finite(&format!("{f}.heading"), *heading)?;
                finite(&format!("{f}.angle_min"), *angle_min)?;
                finite(&format!("{f}.angle_increment"), *angle_increment)?;
                non_negative(&format!("{f}.range_min"), *range_min)?;
                positive(&format!("{f}.range_max"), *range_max)?;
                if range_max <= range_min {
                    return Err(ApiError::invalid(
                        format!("{f}.range_max"),
                        format!("must be above range_min ({range_min})"),
                    ));
                }
                for (k, r) in ranges.iter().enumerate() {
                    if let Some(r) = r {
                        finite(&format!("{f}.ranges.{k}"), *r)?;
                    }
                }
            }
            ObstacleShape::Points { points } => {
                for (k, p) in points.iter().enumerate() {
                    point(&format!("{f}.points.{k}"), p)?;
                }
            }
        }
    }
    Ok(())
}

/// The sensed obstacles' totals against their caps (413 past them).
fn sensed_caps(w: &WorldSpec, limits: &Limits) -> Check {
    let (mut cells, mut rays, mut points) = (0usize, 0usize, 0usize);
    for o in &w.obstacles {
        match &o.shape {
            ObstacleShape::OccupancyGrid { width, height, .. } => {
                cells = cells.saturating_add(width.saturating_mul(*height))
            }
            ObstacleShape::Scan { ranges, .. } => rays += ranges.len(),
            ObstacleShape::Points { points: p } => points += p.len(),
            _ => {}
        }
    }
    for (what, n, cap) in [
        ("grid cells", cells, limits.max_grid_cells),
        ("scan rays", rays, limits.max_scan_rays),
        ("points", points, limits.max_points),
    ] {
        if n > cap {
            return Err(ApiError::too_large("world.obstacles", format!("{n} {what} in all, over the cap of {cap}")));
        }
    }
    Ok(())
}

fn polygon(f: &str, vertices: &[[f64; 2]], holes: &[Vec<[f64; 2]>], limits: &Limits) -> Check {
    let total = vertices.len() + holes.iter().map(Vec::len).sum::<usize>();
    if total > limits.max_polygon_vertices {
        let field = if holes.is_empty() { format!("{f}.vertices") } else { format!("{f}.holes") };
        return Err(ApiError::too_large(
            field,
            format!(
                "{total} vertices, outline and holes together, over the cap of {} per polygon",
                limits.max_polygon_vertices
            ),
        ));
    }
    simple_polygon(&format!("{f}.vertices"), vertices, limits.max_polygon_vertices)?;
    let mut rings = vec![vertices];
    for (k, hole) in holes.iter().enumerate() {
        simple_polygon(&format!("{f}.holes.{k}"), hole, limits.max_polygon_vertices)?;
        rings.push(hole);
    }
    nested(&rings).map_err(|(k, why)| {
        ApiError::invalid(if k == 0 { format!("{f}.vertices") } else { format!("{f}.holes.{}", k - 1) }, why)
    })
}

/// The rings of one polygon, each a simple polygon, the first its outline and the rest holes
/// inside it (a GeoJSON polygon's, at `path.K`).
pub(crate) fn rings(path: &str, rings: &[&[[f64; 2]]]) -> Check {
    for (k, r) in rings.iter().enumerate() {
        simple_polygon(&format!("{path}.{k}"), r, usize::MAX)?;
    }
    nested(rings).map_err(|(k, why)| ApiError::invalid(format!("{path}.{k}"), why))
}

/// Whether holes `rings[1..]` lie inside outline `rings[0]`, apart from it and from each other;
/// else the ring at fault and why.
fn nested(rings: &[&[[f64; 2]]]) -> Result<(), (usize, String)> {
    let all: Vec<Vec<_>> = rings.iter().map(|r| crate::world::outline::edges(r).collect()).collect();
    for k in 1..rings.len() {
        if !crate::world::outline::contains(rings[0], rings[k][0]) {
            return Err((k, "a hole lies inside its polygon's outline".into()));
        }
        for j in 0..k {
            let touch = all[k].iter().any(|&(a, b)| all[j].iter().any(|&(c, d)| segments_touch(a, b, c, d)));
            if touch {
                return Err((k, format!("crosses or touches ring {j}: rings of one polygon stay apart")));
            }
            if j > 0
                && (crate::world::outline::contains(rings[j], rings[k][0])
                    || crate::world::outline::contains(rings[k], rings[j][0]))
            {
                return Err((k, format!("lies inside hole {}, or it inside this one: holes stay apart", j - 1)));
            }
        }
    }
    Ok(())
}

/// A vehicle outline: a simple polygon of at most this many vertices holding the body origin.
const MAX_FOOTPRINT_VERTICES: usize = 64;

fn footprint(o: &crate::world::Outline) -> Check {
    let field = "vehicle.footprint";
    simple_polygon(field, o.vertices(), MAX_FOOTPRINT_VERTICES)?;
    if !crate::world::outline::contains(o.vertices(), [0.0, 0.0]) || o.inner() <= 0.0 {
        return Err(ApiError::invalid(
            field,
            "must hold the body origin [0, 0] inside it (the point the state's position gives): list the vertices about the vehicle's centre, x forward, y starboard",
        ));
    }
    Ok(())
}

/// A simple polygon (3 to `max` vertices, finite, with area, no edge crossing another); `field`
/// names the vertex list.
fn simple_polygon(field: &str, vertices: &[[f64; 2]], max: usize) -> Check {
    let field = field.to_string();
    if vertices.len() < 3 {
        return Err(ApiError::invalid(field, "a polygon needs at least 3 vertices"));
    }
    if vertices.len() > max {
        return Err(ApiError::too_large(field, format!("at most {max} vertices per polygon")));
    }
    for (i, v) in vertices.iter().enumerate() {
        point(&format!("{field}.{i}"), v)?;
    }
    let n = vertices.len();
    let area2: f64 = (0..n)
        .map(|i| {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    if area2.abs() < 1e-6 {
        return Err(ApiError::invalid(field, "the polygon has no area (degenerate)"));
    }
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        if a == b {
            return Err(ApiError::invalid(format!("{field}.{}", (i + 1) % n), "repeats the previous vertex"));
        }
        // Non-adjacent edges must not touch.
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let (c, d) = (vertices[j], vertices[(j + 1) % n]);
            if segments_touch(a, b, c, d) {
                return Err(ApiError::invalid(field, format!("edges {i} and {j} cross: the polygon must be simple")));
            }
        }
    }
    Ok(())
}

fn on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> bool {
    p[0] >= a[0].min(b[0]) && p[0] <= a[0].max(b[0]) && p[1] >= a[1].min(b[1]) && p[1] <= a[1].max(b[1])
}

fn segments_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on_segment(a, b, c))
        || (o2 == 0.0 && on_segment(a, b, d))
        || (o3 == 0.0 && on_segment(c, d, a))
        || (o4 == 0.0 && on_segment(c, d, b))
}

pub fn state(field: &str, s: &StateSpec, v: &Vehicle, world: &World, traffic: &Traffic) -> Check {
    point(&format!("{field}.position"), &s.position)?;
    finite(&format!("{field}.heading"), s.heading)?;
    let speed_cap = 10.0 * v.vx_max.max(v.vy_max);
    for (i, c) in [s.velocity.vx, s.velocity.vy, s.velocity.omega].iter().enumerate() {
        let f = format!("{field}.velocity.{i}");
        finite(&f, *c)?;
        if c.abs() > speed_cap {
            return Err(ApiError::invalid(f, format!("|{c}| is beyond any flyable speed of this vehicle")));
        }
    }
    let clearance = match &v.footprint {
        None => world.distance(s.position[0], s.position[1]) - v.radius,
        Some(o) => world.outline_clearance(o, s.position[0], s.position[1], s.heading),
    };
    if clearance <= 0.0 {
        let footprint = if v.footprint.is_some() {
            "the footprint (outline)".to_string()
        } else {
            format!("the footprint (radius {} m)", v.radius)
        };
        return Err(ApiError::invalid(
            format!("{field}.position"),
            format!("{footprint} overlaps an obstacle or leaves the bounds (clearance {clearance:.2} m)"),
        ));
    }
    let clearance = traffic.distance(s.position[0], s.position[1], 0.0) - v.reach();
    if clearance <= 0.0 {
        return Err(ApiError::invalid(
            format!("{field}.position"),
            format!(
                "the footprint (radius {} m) overlaps a moving obstacle where it is now (clearance {clearance:.2} m)",
                v.reach()
            ),
        ));
    }
    Ok(())
}

/// The goal, or with a route each waypoint (named `route.K`), and that the goal a route was given
/// with is its last waypoint.
pub fn targets(goal: &Goal, route: &[Goal], world: &World) -> Check {
    if route.is_empty() {
        return target("goal", goal, world);
    }
    if route.len() > super::MAX_ROUTE {
        return Err(ApiError::too_large(
            "route",
            format!("{} waypoints, over the cap of {}", route.len(), super::MAX_ROUTE),
        ));
    }
    if route.last() != Some(goal) {
        return Err(ApiError::invalid("goal", "with a route, the goal is its last waypoint: leave goal out"));
    }
    for (k, w) in route.iter().enumerate() {
        target(&format!("route.{k}"), w, world)?;
    }
    Ok(())
}

pub fn goal(g: &Goal, world: &World) -> Check {
    target("goal", g, world)
}

fn target(field: &str, g: &Goal, world: &World) -> Check {
    let at = format!("{field}.position");
    point(&at, &g.position)?;
    positive(&format!("{field}.radius"), g.radius)?;
    let [x, y] = g.position;
    if let Some(b) = &world.bounds
        && b.inside_distance(x, y) <= 0.0
    {
        return Err(ApiError::invalid(
            at,
            format!("[{x}, {y}] lies outside the bounds (min {:?}, max {:?})", b.min, b.max),
        ));
    }
    if let Some(i) = world.obstacles.iter().position(|o| o.signed_distance(x, y) <= 0.0) {
        let kind = world.obstacles[i].shape.type_name();
        return Err(ApiError::invalid(
            at,
            format!("[{x}, {y}] lies inside obstacle {i} ({kind}): world.obstacles.{i}"),
        ));
    }
    Ok(())
}

pub fn max_time(t: f64, dt: f64, limits: &Limits) -> Check {
    positive("max_time", t)?;
    if t > limits.max_sim_time {
        return Err(ApiError::too_large("max_time", format!("must be at most {} s", limits.max_sim_time)));
    }
    if t / dt > limits.max_sim_steps as f64 {
        return Err(ApiError::too_large(
            "max_time",
            format!("max_time / dt is over the cap of {} steps", limits.max_sim_steps),
        ));
    }
    Ok(())
}
