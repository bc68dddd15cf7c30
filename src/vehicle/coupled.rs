//! The response model's step when the vehicle flies the state-space model (`model: state_space`):
//! the longitudinal speed loop is the lags' forward channel, and the lateral speed, bank, roll rate
//! and turn rate move together through the closed loop of `lateral`. Position and heading advance as
//! for the lags (the same functions), so only the velocity and the attitude differ.

use super::lateral::{Lateral, StateSpace};
use super::response::{Response, SNAP_RATE, SNAP_SPEED, lag};
use super::state::{Attitude, Command, Pose, State, Velocity};

impl Response {
    pub(super) fn coupled_step(&self, ss: &StateSpace, pose: &Pose, command: &Command) -> Pose {
        let (s, v) = (&pose.state, &self.vehicle);
        let vc = v.transition_speed;
        let mut vx_cmd = command.vx.clamp(v.vx_min, v.vx_max);
        // At hover speed the autopilot stays in TRC, capping forward speed at the transition speed, while
        // the lateral speed exceeds its exit speed. The lags snap onto zero there; here a turn at hover
        // speed leaves a few mm/s of lateral speed that would otherwise hold the aircraft below v_c.
        if s.velocity.vy.abs() > v.trc_exit_speed() && s.velocity.vx <= vc {
            vx_cmd = vx_cmd.min(vc);
        }
        let vx = lag(s.velocity.vx, vx_cmd, self.alpha_x, v.ax_max * self.dt, SNAP_SPEED);
        let vy_cmd = if vx > vc { 0.0 } else { command.vy.clamp(-v.vy_max, v.vy_max) };
        // The turn reference: inside the envelope at the new speed, and no farther from the turn rate
        // flown than the yaw loop can close at omega_dot_max (its rate is (r_ref - r) / tau_omega).
        let (limit, r) = (self.turn_limit(vx), s.velocity.omega);
        let reach = v.omega_dot_max * v.tau_omega;
        let r_cmd = command.omega.clamp(-limit, limit).clamp(r - reach, r + reach);
        let x = Lateral::new(s.velocity.vy, pose.attitude.roll_rate, pose.attitude.bank, r);
        let next = ss.step(&x, vx, vy_cmd, r_cmd);
        let omega = if (next[3] - r_cmd).abs() <= SNAP_RATE { r_cmd } else { next[3] };
        let (cos, sin) = pose.cos_sin();
        let (cos, sin, heading) = self.heading_step(cos, sin, s.heading, omega);
        let vy = next[0];
        let (x, y) = self.advance(s.x, s.y, cos, sin, vx, vy);
        let state = State { x, y, heading, velocity: Velocity { vx, vy, omega } };
        Pose::with_cos_sin(state, cos, sin).with_attitude(Attitude { roll_rate: next[1], bank: next[2] })
    }
}

#[cfg(test)]
mod tests {
    use crate::api::{Engine, planner_for};
    use crate::sim::{self, Budget};
    use crate::vehicle::{ResponseModel, State};
    use crate::world::Traffic;

    /// Within a flight the planner plans from the simulator's pose, attitude and all: every
    /// prediction's first step is bit for bit the step the simulator then flies, and the simulator's
    /// flight is this loop's.
    #[test]
    fn predictions_are_what_the_simulator_flies() {
        let engine = Engine::default();
        let mut req = crate::scenarios::by_name("narrow-passage").expect("built-in").request;
        req.vehicle.model = ResponseModel::StateSpace;
        let map = engine
            .map(
                &req.world,
                req.planner.clearance_horizon(&req.vehicle) + req.vehicle.reach(),
                crate::scaling::field_spacing(&req.vehicle),
            )
            .unwrap();
        let start = State::from(&req.start);
        let mut planner = planner_for(&req.vehicle, &req.planner, &map, &req.goal);
        let mut pose = planner.response.pose(&start);
        let mut banked = false;
        let mut flown = Vec::new();
        for k in 0..60 {
            let plan =
                planner.plan_from(&pose, &req.goal, &map.field, &Traffic::default(), k as f64 * req.planner.dt, false);
            let next = planner.response.step(&pose, &plan.command);
            assert_eq!(plan.predicted[0].1, next.state, "cycle {k}");
            banked |= next.attitude.bank.abs() > 0.01;
            pose = next;
            flown.push(pose.state);
        }
        assert!(banked, "the flight banks somewhere, so the attitude carried matters");
        let mut planner = planner_for(&req.vehicle, &req.planner, &map, &req.goal);
        let flight = sim::simulate(
            &mut planner,
            &map.world,
            &map.field,
            &Traffic::default(),
            &start,
            std::slice::from_ref(&req.goal),
            Budget::new(12.0),
            None,
            sim::no_clock,
        );
        for (k, s) in flight.steps.iter().skip(1).take(flown.len()).enumerate() {
            assert_eq!(s.state, flown[k], "step {}", k + 1);
        }
    }
}

#[cfg(test)]
mod trim {
    use crate::envelope::EnvelopeReading;
    use crate::vehicle::{Response, ResponseModel, State, Vehicle, Velocity};

    /// A state from the wire starts at trim: holding its own velocity as the command, it stays
    /// there (a sidestep at hover, a coordinated turn at speed).
    #[test]
    fn a_wire_state_at_trim_holds_its_velocity() {
        let v = Vehicle { model: ResponseModel::StateSpace, ..Vehicle::default() };
        let r = Response::new(&v, 0.2, EnvelopeReading::Coordinated);
        for velocity in [Velocity::new(0.0, 3.0, 0.0), Velocity::new(25.0, 0.0, 0.1), Velocity::new(8.0, 0.0, 0.2)] {
            let start = r.pose(&State { x: 0.0, y: 0.0, heading: 0.0, velocity });
            let mut p = start;
            for _ in 0..10 {
                p = r.step(&p, &velocity);
            }
            let (a, b) = (p.state.velocity, velocity);
            assert!(
                (a.vx - b.vx).abs() < 1e-9 && (a.vy - b.vy).abs() < 0.01 && (a.omega - b.omega).abs() < 1e-3,
                "{a:?} from {b:?}"
            );
            assert!(
                (p.attitude.bank - start.attitude.bank).abs() < 0.005,
                "{:?} from {:?}",
                p.attitude,
                start.attitude
            );
        }
    }
}
