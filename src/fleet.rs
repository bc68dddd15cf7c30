//! A fleet in one simulation: several vehicles flown side by side on one clock, each avoiding the
//! others, and a referee that checks every pair exactly along the two flown segments.
//!
//! How a vehicle sees the others: each announces, with every plan, its *intent*: the first control
//! period of the command it chose and then the braking path that made that command admissible
//! (`Plan::intent`). The others plan against those paths as moving obstacles (time-indexed, like
//! any moving obstacle), one vehicle after the other in fleet order, each against the latest
//! announcement of every other. That keeps passive safety for the fleet: in each cycle, for every
//! pair, the one that plans later checks its own first period and braking path against the other's
//! first period and braking path, so if both then brake, they stay apart; and a vehicle that finds
//! nothing new keeps braking along the path it announced, which the others have already avoided.
//! Before a vehicle's first plan it announces straight braking from its start. A vehicle whose
//! flight has ended at its goal (or stalled, or ran out of time) brakes along the path it last
//! announced, which the others are avoiding (they avoid that path, not the point where the flight
//! ended). One ended by a contact stays where it is. And where a vehicle comes to rest must stay off
//! the rest of every other's announced path (`Traffic::rest_clearance` in the braking check): that
//! path is the other's way to rest, fixed, so the pair's check runs until both are at rest.
//!
//! Symmetric encounters: the fleet order breaks the symmetry. Two aircraft head-on never see the
//! same picture: the second plans against the first's fresh choice.
//!
//! Limits: the guarantee is for this simulator's vehicles, which follow their announcements; a
//! contact is refereed, never hidden (the vehicle that drove into the other is `collided`, one at
//! rest or moving away is `struck`).

use crate::planner::Planner;
use crate::rollout::{Goal, braking_positions};
use crate::sim::{Budget, Clock, Flight, Outcome, Sortie};
use crate::vehicle::{Pose, State, Velocity};
use crate::world::{Announced, ClearanceField, Traffic, World, closest_between};
use std::sync::atomic::AtomicBool;

/// One vehicle of the fleet, with the map built for it (the field's reach follows the vehicle).
pub struct Member<'a> {
    pub planner: Planner,
    pub world: &'a World,
    pub field: &'a ClearanceField,
    pub start: State,
    /// Waypoints in order; the last is the goal.
    pub route: Vec<Goal>,
    pub budget: Budget,
}

/// The closest two footprints came to each other (centre distance minus both radii, m), which
/// two (indices into the fleet), and when (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    pub distance: f64,
    pub between: [usize; 2],
    pub t: f64,
}

pub struct FleetFlight {
    pub flights: Vec<Flight>,
    /// `None` for a fleet of one.
    pub closest: Option<Approach>,
}

/// Fly every member from its start to its goal on one clock (all plan at the same `dt`), among
/// `traffic` and each other. `cancel` and `clock` as for [`crate::sim::simulate`].
pub fn simulate_fleet(
    members: &mut [Member],
    traffic: &Traffic,
    cancel: Option<&AtomicBool>,
    clock: Clock,
) -> FleetFlight {
    let n = members.len();
    let dt = members.first().map_or(0.2, |m| m.planner.params.dt);
    let radius: Vec<f64> = members.iter().map(|m| m.planner.vehicle().reach()).collect();
    let mut sorties: Vec<Sortie> =
        members.iter().map(|m| Sortie::new(&m.planner, m.world, traffic, &m.start, &m.route, m.budget)).collect();
    let position = |s: &Sortie| (s.pose.state.x, s.pose.state.y);
    let mut closest: Option<Approach> = None;
    let mut note = |d: f64, i: usize, j: usize, t: f64| {
        if closest.is_none_or(|c| d < c.distance) {
            closest = Some(Approach { distance: d, between: [i, j], t });
        }
    };
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (position(&sorties[i]), position(&sorties[j]));
            note((a.0 - b.0).hypot(a.1 - b.1) - radius[i] - radius[j], i, j, 0.0);
        }
    }
    let mut announced: Vec<Announced> = members
        .iter()
        .zip(&radius)
        // Before its first plan a vehicle announces straight braking from its start.
        .map(|(m, &r)| {
            Announced::new(
                0.0,
                dt,
                braking_positions(&m.planner.response, &m.planner.response.pose(&m.start), &Velocity::ZERO),
                r,
            )
        })
        .collect();
    // A vehicle whose flight ended other than by a contact (at its goal, stalled, out of time) goes
    // on along the braking path it last announced, which the others are avoiding; one ended by a
    // contact stays where it is.
    let mut braking = vec![false; n];
    let mut k = 0usize;
    loop {
        let t = k as f64 * dt;
        let place = |i: usize, t: f64, sorties: &[Sortie], announced: &[Announced], braking: &[bool]| {
            if braking[i] { announced[i].at(t) } else { position(&sorties[i]) }
        };
        let from: Vec<(f64, f64)> = (0..n).map(|i| place(i, t, &sorties, &announced, &braking)).collect();
        let mut next: Vec<Option<Pose>> = vec![None; n];
        for i in 0..n {
            if sorties[i].outcome.is_some() {
                continue;
            }
            let seen = Traffic {
                movers: traffic.movers.clone(),
                announced: (0..n).filter(|&j| j != i).map(|j| announced[j].clone()).collect(),
            };
            let m = &mut members[i];
            next[i] = sorties[i].plan(&mut m.planner, m.field, &seen, cancel, clock);
            if next[i].is_some() {
                announced[i] = Announced::new(t, dt, std::mem::take(&mut sorties[i].intent), radius[i]);
            } else {
                braking[i] = true;
            }
        }
        if next.iter().all(Option::is_none) {
            break;
        }
        for (i, p) in next.iter().enumerate() {
            if let Some(p) = p {
                let m = &members[i];
                sorties[i].fly(m.world, traffic, *p);
            }
        }
        let stop = |i: usize, at: (f64, f64), announced: &mut [Announced]| {
            announced[i] = Announced::new(t + dt, dt, vec![at], radius[i])
        };
        for i in 0..n {
            if next[i].is_some() && sorties[i].outcome.is_some() {
                stop(i, position(&sorties[i]), &mut announced);
            }
        }
        // Every pair, along both segments of this period.
        let to: Vec<(f64, f64)> = (0..n).map(|i| place(i, t + dt, &sorties, &announced, &braking)).collect();
        for i in 0..n {
            for j in i + 1..n {
                let (d, s) = closest_between(from[i], to[i], from[j], to[j]);
                let gap = d - radius[i] - radius[j];
                note(gap, i, j, t + s * dt);
                if gap > 0.0 {
                    continue;
                }
                for (me, other) in [(i, j), (j, i)] {
                    if next[me].is_none() || sorties[me].outcome.is_some() {
                        continue;
                    }
                    // Its own displacement brought it nearer to where the other got to: its doing.
                    let (a, b, o) = (from[me], to[me], to[other]);
                    let into = (b.0 - o.0).hypot(b.1 - o.1) < (a.0 - o.0).hypot(a.1 - o.1) - 1e-9;
                    sorties[me].end(if into { Outcome::Collided } else { Outcome::Struck }, t + dt, gap);
                    stop(me, to[me], &mut announced);
                }
            }
        }
        k += 1;
    }
    FleetFlight { flights: sorties.into_iter().map(Sortie::finish).collect(), closest }
}
