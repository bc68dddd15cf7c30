//! Distance: keep clear of obstacles along the rollout.

use std::sync::Arc;

use super::{Critic, CycleContext};
use crate::rollout::Rollout;
use crate::world::CostToGo;

/// Paper Eq. 11 as we read it: the smallest clearance along the rollout over the obstacle
/// influence distance R_max, clamped to [0, 1].
pub struct PaperDistance {
    pub influence: f64,
}

impl Critic for PaperDistance {
    fn score(&self, _: &CycleContext, r: &Rollout) -> f64 {
        (r.min_clearance / self.influence).clamp(0.0, 1.0)
    }
}

/// The same shape with a scale of about a corridor's usable half-width (`clearance_scale`, default
/// 4 m) instead of R_max = 30 m, which repelled every mode from walls 30 m away (the third failure mechanism,
/// mechanism 3).
pub struct Clearance {
    pub scale: f64,
}

impl Critic for Clearance {
    fn score(&self, cx: &CycleContext, r: &Rollout) -> f64 {
        PaperDistance { influence: self.scale }.score(cx, r)
    }
}

/// The default objective's clearance: the smallest escape clearance along the rollout (see
/// `rollout::Escape`) over `scale`, clamped to [0, 1]. Scoring the plain smallest clearance of a 5 s
/// constant-command rollout, most of which is never flown, punished every speed above a crawl: a
/// vehicle in open air with the nearest obstacle 7 m away slowed to a stop.
///
/// The scale is no larger than the room the shortest path leaves over the next horizon's flight
/// (`CostToGo::room_ahead`): comfort is kept where the map leaves room for it. Asked for everywhere,
/// it bought clearance the way ahead cannot give at any price in time: among posts 0.6 m apart a
/// robot-sized vehicle slid sideways out of every gap (0.3 m more clearance for 2.3 s more time to
/// go, posts family) and hovered where its non-holonomic subset flew through at top speed.
pub struct EscapeClearance {
    pub scale: f64,
    pub navigation: Option<Arc<CostToGo>>,
    /// The scale this cycle (set by `prepare`).
    effective: f64,
}

impl EscapeClearance {
    pub fn new(scale: f64, navigation: Option<Arc<CostToGo>>) -> Self {
        EscapeClearance { scale, navigation, effective: scale }
    }
}

impl Critic for EscapeClearance {
    fn prepare(&mut self, cx: &CycleContext) {
        let v = cx.vehicle;
        let ahead = cx.state.velocity.vx.abs().max(v.transition_speed.min(v.vx_max)) * cx.horizon;
        let room = self.navigation.as_ref().and_then(|nav| nav.room_ahead(cx.state.x, cx.state.y, ahead));
        // Half a footprint radius at least: a rollout that scrapes past at the braking check's
        // edge must still score below one that keeps clear where the path ahead is tight. Half a
        // radius and a tenth of the scale both once left a non-holonomic flight at rest against a
        // post, but that stall was the clearance refinement's (see `rollout::tolerance`). With it
        // mended, on development seeds 5, 72 and 73 (154 maps): one radius, 124 maps with the
        // hybrid within 1.05 x of the best other mode, median time / t_lb 1.53 / 1.61 / 1.55; half
        // a radius, 128 and 1.48 / 1.56 / 1.53, keeping 0.86-1.02 m median clearance against
        // 0.99-1.06 m.
        self.effective = room.map_or(self.scale, |r| r.clamp((0.5 * v.reach()).min(self.scale), self.scale));
    }
    fn score(&self, _: &CycleContext, r: &Rollout) -> f64 {
        (r.escape_clearance / self.effective).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::critics::tests::{context, rollout_ending_at};

    #[test]
    fn eq_11_at_its_edges() {
        let (state, goal, vehicle) = context();
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        let paper = PaperDistance { influence: 30.0 };
        r.min_clearance = 15.0;
        assert!((paper.score(&cx, &r) - 0.5).abs() < 1e-12);
        r.min_clearance = 45.0;
        assert_eq!(paper.score(&cx, &r), 1.0);
        r.min_clearance = -0.1;
        assert_eq!(paper.score(&cx, &r), 0.0);
        r.min_clearance = 2.0;
        assert!((Clearance { scale: 4.0 }.score(&cx, &r) - 0.5).abs() < 1e-12);
    }

    /// The vehicle's way to a target 40 m north of it runs between two posts of radius 1 m at
    /// 20 m, centred `half_gap` + 1 m either side of it: `EscapeClearance` at the paper's 4 m
    /// scale, prepared at the vehicle's start, scoring rollouts of the given escape clearance.
    fn through_a_gap(half_gap: f64) -> impl Fn(f64) -> f64 {
        use crate::world::{Bounds, ClearanceField, Obstacle, ObstacleShape, World};
        let bounds = Bounds { min: [-10.0, -30.0], max: [60.0, 30.0] };
        let post = |y: f64| Obstacle::new(ObstacleShape::Circle { center: [20.0, y], radius: 1.0 }).unwrap();
        let world = World::new(vec![post(half_gap + 1.0), post(-half_gap - 1.0)], Some(bounds));
        let field = ClearanceField::build(&world, 5.5, 0.25, 1_000_000);
        let nav = Arc::new(CostToGo::build(&field, &bounds, [40.0, 0.0], 1.5, 0.0, 1.0, 1_000_000));
        let (state, mut goal, vehicle) = context();
        goal.position = [40.0, 0.0];
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 40.0 };
        let mut term = EscapeClearance::new(4.0, Some(nav));
        term.prepare(&cx);
        move |clearance| {
            let cx =
                CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 40.0 };
            let mut r = rollout_ending_at(0.0, 0.0, 0.0);
            r.escape_clearance = clearance;
            term.score(&cx, &r)
        }
    }

    #[test]
    fn the_escape_clearance_asks_no_more_room_than_the_way_ahead_leaves() {
        // The gap leaves the 1.5 m footprint 2.5 m either side: passing at 2.5 m is all the room
        // there is, full marks; touching is none, and 1 m scores against the 2.5 m, not the 4.
        let score = through_a_gap(4.0);
        assert!(score(2.5) > 0.97, "{}", score(2.5));
        assert_eq!(score(0.0), 0.0);
        assert!((score(1.0) - 0.4).abs() < 0.02, "{}", score(1.0));
        // Without the way ahead it is the plain ratio.
        let (state, goal, vehicle) = context();
        let cx = CycleContext { state: &state, goal: &goal, vehicle: &vehicle, horizon: 5.0, distance_to_goal: 100.0 };
        let mut plain = EscapeClearance::new(4.0, None);
        plain.prepare(&cx);
        let mut r = rollout_ending_at(0.0, 0.0, 0.0);
        r.escape_clearance = 1.0;
        assert_eq!(plain.score(&cx, &r), 0.25);
    }

    #[test]
    fn however_tight_the_way_ahead_the_term_asks_for_half_a_footprint_radius() {
        // The gap leaves the footprint 0.25 m either side; the term still asks for 0.75 m.
        let score = through_a_gap(1.75);
        assert!((score(0.375) - 0.5).abs() < 1e-12, "{}", score(0.375));
        assert_eq!(score(0.75), 1.0);
    }
}
