//! The fan of one planning cycle: every candidate starts from the same state, and most of a rollout
//! does not depend on the whole command. The forward/lateral response depends only on the (vx, vy)
//! pair, and the turn response only on omega and the forward-speed profile (through the envelope;
//! below the transition speed the envelope is the constant omega_max, so there only on omega). Computing those once and sharing them turns each
//! candidate's rollout into a position sum and a clearance lookup per step: several times cheaper, and
//! bit for bit the same numbers as `Response::step` (the same functions in the same order).

use std::collections::HashMap;

use crate::rollout::held_at;
use crate::vehicle::{Command, Pose, Response, State, Velocity};

/// Tables for one cycle; reuse one `Fan` across cycles to keep its buffers.
#[derive(Default)]
pub struct Fan {
    steps: usize,
    /// The current pair's (vx, vy) after each step.
    pair: Vec<(f64, f64)>,
    pair_cmd: Option<(f64, f64, bool)>,
    /// The current pair never exceeds the transition speed: its turn tables are shareable.
    pair_low_speed: bool,
    /// (omega, cos, sin, heading) after each step, for shared omega commands, `steps` rows each.
    turn_shared: Vec<(f64, f64, f64, f64)>,
    shared_index: HashMap<(u64, bool), usize>,
    /// Above the transition speed the envelope varies with vx, so turn tables are shared only
    /// between pairs with the same vx profile: consecutive pairs (one vx command, several vy) have it.
    profile_vx: Vec<f64>,
    turn_profile: Vec<(f64, f64, f64, f64)>,
    profile_index: HashMap<(u64, bool), usize>,
}

impl Fan {
    /// Forget the tables of the previous cycle.
    pub fn reset(&mut self, steps: usize) {
        self.steps = steps;
        self.pair_cmd = None;
        self.turn_shared.clear();
        self.shared_index.clear();
        self.profile_vx.clear();
        self.turn_profile.clear();
        self.profile_index.clear();
    }

    fn turn_rows(
        response: &Response,
        start: &Pose,
        command: &Command,
        tail: Option<(usize, Command)>,
        pair: &[(f64, f64)],
        out: &mut Vec<(f64, f64, f64, f64)>,
    ) {
        let (mut cos, mut sin) = start.cos_sin();
        let mut heading = start.state.heading;
        let mut omega = start.state.velocity.omega;
        for (i, &(vx, _)) in pair.iter().enumerate() {
            omega = response.turn_step(omega, held_at(command, tail, i + 1).omega, vx);
            (cos, sin, heading) = response.heading_step(cos, sin, heading, omega);
            out.push((omega, cos, sin, heading));
        }
    }

    /// A closure giving the pose after step k (1-based) of `command` from `start`, switching to
    /// `tail` after its step count (`RolloutSetup::tail`; within one cycle a (vx, vy) pair's tail
    /// pair is always the same). Candidates should come grouped by (vx, vy), as `window::candidates`
    /// orders them, for the pair table to be reused.
    pub fn poses<'a>(
        &'a mut self,
        response: &'a Response,
        start: &Pose,
        command: &Command,
        tail: Option<(usize, Command)>,
    ) -> impl FnMut(usize) -> Pose + 'a {
        let n = self.steps;
        if self.pair_cmd != Some((command.vx, command.vy, tail.is_some())) {
            self.pair.clear();
            let (mut vx, mut vy) = (start.state.velocity.vx, start.state.velocity.vy);
            for i in 0..n {
                let held = held_at(command, tail, i + 1);
                (vx, vy) = response.translation_step(vx, vy, held.vx, held.vy);
                self.pair.push((vx, vy));
            }
            self.pair_cmd = Some((command.vx, command.vy, tail.is_some()));
            let vc = response.vehicle.transition_speed;
            self.pair_low_speed = self.pair.iter().all(|&(vx, _)| vx <= vc);
            if !self.pair_low_speed && !self.pair.iter().map(|p| p.0).eq(self.profile_vx.iter().copied()) {
                self.profile_vx.clear();
                self.profile_vx.extend(self.pair.iter().map(|p| p.0));
                self.turn_profile.clear();
                self.profile_index.clear();
            }
        }
        let (rows, index) = if self.pair_low_speed {
            (&mut self.turn_shared, &mut self.shared_index)
        } else {
            (&mut self.turn_profile, &mut self.profile_index)
        };
        let len = rows.len();
        let at = *index.entry((command.omega.to_bits(), tail.is_some())).or_insert(len);
        if at == len {
            Self::turn_rows(response, start, command, tail, &self.pair, rows);
        }
        let turn = &rows[at..at + n];
        let pair = &self.pair;
        let (mut x, mut y) = (start.state.x, start.state.y);
        move |k| {
            let (vx, vy) = pair[k - 1];
            let (omega, cos, sin, heading) = turn[k - 1];
            (x, y) = response.advance(x, y, cos, sin, vx, vy);
            Pose::with_cos_sin(State { x, y, heading, velocity: Velocity { vx, vy, omega } }, cos, sin)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::EnvelopeReading;
    use crate::vehicle::Vehicle;

    #[test]
    fn shared_tables_give_exactly_what_stepping_gives() {
        let r = Response::new(&Vehicle::default(), 0.2, EnvelopeReading::Coordinated);
        let mut fan = Fan::default();
        for straighten in [None, Some(5)] {
            for start_v in [Velocity::new(3.0, 1.0, 0.1), Velocity::new(22.0, 0.0, -0.05)] {
                let start = Pose::new(State { x: 5.0, y: -3.0, heading: 3.1, velocity: start_v });
                fan.reset(25);
                for c in [
                    Velocity::new(10.0, 2.0, 0.2),
                    Velocity::new(10.0, 2.0, -0.3),
                    Velocity::new(10.0, -1.0, 0.2),
                    Velocity::new(25.0, 0.0, 0.1),
                    Velocity::new(10.0, 2.0, 0.2),
                ] {
                    let tail = straighten.map(|after| (after, Velocity::new(c.vx, 0.0, 0.0)));
                    let mut p = start;
                    let mut poses = fan.poses(&r, &start, &c, tail);
                    for k in 1..=25 {
                        p = r.step(&p, &crate::rollout::held_at(&c, tail, k));
                        let q = poses(k);
                        assert_eq!(p.state, q.state, "step {k} of {c:?} from {start_v:?}, tail {tail:?}");
                    }
                }
            }
        }
    }
}
