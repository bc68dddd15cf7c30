//! The state-space response model's lateral-directional axis (paper Eq. 1 and Eq. 3, closed by the
//! control loops of its section 2.1-2.3). docs/vehicle.md, "The state-space model", says where the numbers
//! come from and what they leave out.
//!
//! One state vector serves both flight regimes: x = [vy, p, phi, r] (lateral body speed m/s, roll
//! rate rad/s, bank rad, yaw rate rad/s). At hover this is Eq. 1. In forward flight at speed vx, Eq. 3
//! is the same equations written for side slip beta = vy / vx: its first row is this one's divided by
//! vx, and its "-1" in the r column is this one's -vx (the centripetal term). Writing the model in vy
//! keeps the rollout's velocity (vx, vy, omega) what it is for the lags, with r = omega.
//!
//! Inputs are the lateral cyclic and the pedal, in the source's stick units of -1..1. The autopilot
//! (section 2.3) is two loops: a continuous inner loop (roll attitude, yaw rate or turn
//! coordination) that runs far faster than the planner and is part of the linear closed loop, and an
//! outer loop sampled once a control period that turns the planner's (vy, omega) command into the
//! held references (phi_ref, r_ref), clamped where an autopilot clamps them (bank, lateral
//! acceleration, turn envelope, turn acceleration). The closed inner loop with its references held
//! for dt is discretised exactly (zero-order hold), once per scheduling node of forward speed.

use nalgebra::{SMatrix, SVector};

use super::limits::{G, Vehicle};

pub type Lateral = SVector<f64, 4>;
type Matrix4 = SMatrix<f64, 4, 4>;
type Matrix42 = SMatrix<f64, 4, 2>;

/// Stability and control derivatives of the lateral-directional model, per second (SI), for the
/// inputs in stick units. docs/vehicle.md, "The state-space model", gives their source and our reductions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivatives {
    /// Side force: 1/s, (m/s^2)/(rad/s), (m/s^2)/stick.
    pub y_v: f64,
    pub y_p: f64,
    pub y_lat: f64,
    /// Rolling moment L': (rad/s^2)/(m/s), 1/s, 1/s, (rad/s^2)/stick.
    pub l_v: f64,
    pub l_p: f64,
    pub l_r: f64,
    pub l_lat: f64,
    /// Yawing moment N': (rad/s^2)/(m/s), 1/s, 1/s, (rad/s^2)/stick.
    pub n_v: f64,
    pub n_p: f64,
    pub n_r: f64,
    pub n_ped: f64,
}

/// Main-rotor flapping time constant of the source's hover model, s (1/21.74).
const TAU_FLAP: f64 = 1.0 / 21.74;
/// Roll moment per unit lateral flapping, 1/s^2, and lateral flapping per unit lateral stick, rad.
const L_FLAP: f64 = 166.0;
const FLAP_LAT: f64 = 3.043;

/// The Yamaha R-MAX at hover as a secondary source tabulates it (docs/vehicle.md), with the rotor's
/// flapping residualised (it settles in 0.046 s, well inside one 0.2 s period): b = tau_f (B_lat
/// delta_lat - p), so L_p = -L_b tau_f, L_lat = L_b tau_f B_lat, Y_p = -g tau_f, Y_lat = g tau_f B_lat.
pub const R_MAX_HOVER: Derivatives = Derivatives {
    y_v: -0.154,
    y_p: -G * TAU_FLAP,
    y_lat: G * TAU_FLAP * FLAP_LAT,
    l_v: 0.143,
    l_p: -L_FLAP * TAU_FLAP,
    l_r: 0.0,
    l_lat: L_FLAP * TAU_FLAP * FLAP_LAT,
    n_v: 0.0,
    n_p: 0.03,
    n_r: -4.23,
    n_ped: 33.1,
};

/// Which loops fly the aircraft (paper section 2.3): below the transition speed TRC (lateral speed
/// through bank) with heading-rate control on the pedal; above it bank-to-turn with the pedal
/// coordinating the turn (side slip to zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    Hover,
    Forward,
}

/// The gains of both regimes, chosen from the vehicle's own time constants so that the two response
/// models are comparable: the lateral speed loop has time constant tau_y, the yaw loop tau_omega.
#[derive(Clone, Copy, Debug)]
pub struct Gains {
    /// Roll attitude loop: natural frequency rad/s and damping ratio.
    pub roll_frequency: f64,
    pub roll_damping: f64,
    /// Lateral speed loop (TRC), 1/s: 1 / tau_y.
    pub speed: f64,
    /// Yaw loop, 1/s: 1 / tau_omega.
    pub yaw: f64,
    /// Side slip decay the pedal aims for in a coordinated turn, 1/s.
    pub slip: f64,
}

impl Gains {
    pub fn for_vehicle(v: &Vehicle) -> Self {
        Gains {
            roll_frequency: 4.0,
            roll_damping: 0.8,
            speed: 1.0 / v.tau_y,
            yaw: 1.0 / v.tau_omega,
            slip: 0.5 / v.tau_omega,
        }
    }
}

/// Eq. 1 (Eq. 3 in vy) at forward speed `vx`: x' = A x + B [delta_lat, delta_ped].
pub fn open_loop(d: &Derivatives, vx: f64) -> (Matrix4, Matrix42) {
    #[rustfmt::skip]
    let a = Matrix4::new(
        d.y_v, d.y_p, G,   -vx,
        d.l_v, d.l_p, 0.0, d.l_r,
        0.0,   1.0,   0.0, 0.0,
        d.n_v, d.n_p, 0.0, d.n_r,
    );
    #[rustfmt::skip]
    let b = Matrix42::new(
        d.y_lat, 0.0,
        d.l_lat, 0.0,
        0.0,     0.0,
        0.0,     d.n_ped,
    );
    (a, b)
}

/// The inner loops closed: x' = A_cl x + B_cl [phi_ref, r_ref].
///
/// Roll: delta_lat = (w^2 (phi_ref - phi) - k_p p - L_v vy) / L_lat with k_p = L_p + 2 zeta w, so
/// that the roll axis is p' = -2 zeta w p - w^2 (phi - phi_ref) (the speed-stability moment cancelled).
/// Yaw at hover: delta_ped = (k (r_ref - r) - N_r r_ref - N_v vy - N_p p) / N_ped with k = N_r + 1 /
/// tau_omega, so r' = (r_ref - r) / tau_omega. In forward flight the pedal's reference is the
/// coordinated rate of the bank flown, g phi / vx, plus slip / vx * vy (yaw into the slip), so the
/// side slip decays and the turn rate follows the bank.
pub fn closed_loop(d: &Derivatives, k: &Gains, vx: f64, regime: Regime) -> (Matrix4, Matrix42) {
    let (a, b) = open_loop(d, vx);
    let w = k.roll_frequency;
    let k_p = d.l_p + 2.0 * k.roll_damping * w;
    let k_r = d.n_r + k.yaw;
    // delta = -K x + F ref.
    let mut gain = SMatrix::<f64, 2, 4>::zeros();
    let mut feed = SMatrix::<f64, 2, 2>::zeros();
    gain[(0, 0)] = d.l_v / d.l_lat;
    gain[(0, 1)] = k_p / d.l_lat;
    gain[(0, 2)] = w * w / d.l_lat;
    feed[(0, 0)] = w * w / d.l_lat;
    // Pedal: delta_ped = (k_r (r_ref - r) - N_r r_ref - N_v vy - N_p p) / N_ped, with r_ref either the
    // held reference (hover) or the coordinated rate c x (forward flight).
    let (ref_state, ref_held) = match regime {
        Regime::Hover => ([0.0; 4], 1.0),
        Regime::Forward => ([k.slip / vx, 0.0, G / vx, 0.0], 0.0),
    };
    let pedal = |i: usize, own: f64| ((k_r - d.n_r) * ref_state[i] - own) / d.n_ped;
    gain[(1, 0)] = -pedal(0, d.n_v);
    gain[(1, 1)] = -pedal(1, d.n_p);
    gain[(1, 2)] = -pedal(2, 0.0);
    gain[(1, 3)] = k_r / d.n_ped;
    feed[(1, 1)] = (k_r - d.n_r) * ref_held / d.n_ped;
    (a - b * gain, b * feed)
}

/// Exact discretisation for a step `dt` with the input held (zero-order hold): the exponential of
/// the augmented matrix [A B; 0 0] dt is [Phi Gamma; 0 I].
pub fn zero_order_hold(a: &Matrix4, b: &Matrix42, dt: f64) -> (Matrix4, Matrix42) {
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * dt));
    m.fixed_view_mut::<4, 2>(0, 4).copy_from(&(b * dt));
    let e = m.exp();
    (e.fixed_view::<4, 4>(0, 0).into_owned(), e.fixed_view::<4, 2>(0, 4).into_owned())
}

/// Scheduling nodes of forward speed, m/s apart: the matrices at the nearest node are used.
pub const NODE_SPACING: f64 = 0.5;

/// Bank, roll rate and lateral speed closer to zero than these, with nothing commanded, snap to
/// exact zero (as the lags snap), so that braking ends in a finite number of steps.
pub const SNAP_BANK: f64 = 0.001;
pub const SNAP_ROLL_RATE: f64 = 0.001;

#[derive(Clone, Debug)]
struct Node {
    phi: Matrix4,
    gamma: Matrix42,
}

/// The discretised closed loop at every scheduling node, for one (vehicle, dt).
#[derive(Clone, Debug)]
pub struct StateSpace {
    pub derivatives: Derivatives,
    pub gains: Gains,
    vx_min: f64,
    hover: Vec<Node>,
    forward: Vec<Node>,
    transition_speed: f64,
    /// Largest bank the outer loop asks for, rad: bank_max, or less if ay_max needs less.
    pub bank_limit: f64,
}

impl StateSpace {
    pub fn new(v: &Vehicle, dt: f64) -> Self {
        let (d, gains) = (R_MAX_HOVER, Gains::for_vehicle(v));
        let count = ((v.vx_max - v.vx_min) / NODE_SPACING).round() as usize + 1;
        let speed = |i: usize| v.vx_min + i as f64 * NODE_SPACING;
        let node = |vx: f64, regime| {
            let (a, b) = closed_loop(&d, &gains, vx, regime);
            let (phi, gamma) = zero_order_hold(&a, &b, dt);
            Node { phi, gamma }
        };
        // Forward flight is flown above the transition speed only; below 1 m/s, where g / vx blows
        // up, its nodes repeat the hover loop (read only with a transition speed under 1 m/s).
        let forward =
            (0..count).map(|i| node(speed(i), if speed(i) >= 1.0 { Regime::Forward } else { Regime::Hover })).collect();
        StateSpace {
            derivatives: d,
            gains,
            vx_min: v.vx_min,
            hover: (0..count).map(|i| node(speed(i), Regime::Hover)).collect(),
            forward,
            transition_speed: v.transition_speed,
            bank_limit: v.bank_max.min((v.ay_max / G).atan()),
        }
    }

    pub fn regime(&self, vx: f64) -> Regime {
        if vx > self.transition_speed { Regime::Forward } else { Regime::Hover }
    }

    /// Forward speed (m/s) of the node whose matrices fly at `vx`.
    pub fn node_speed(&self, vx: f64) -> f64 {
        self.vx_min + self.node_index(vx) as f64 * NODE_SPACING
    }

    fn node_index(&self, vx: f64) -> usize {
        (((vx - self.vx_min) / NODE_SPACING).round().max(0.0) as usize).min(self.hover.len() - 1)
    }

    /// The outer loop: the held references (phi_ref, r_ref) for a lateral speed command `vy_cmd` and
    /// turn-rate command `r_cmd` (both already clamped to the vehicle's limits) at forward speed `vx`.
    /// The bank is the coordinated bank of the commanded turn, vx r / g (the linear model's g phi is
    /// the small-angle g tan phi), plus at hover the TRC loop's bank for the lateral speed error.
    pub fn references(&self, x: &Lateral, vx: f64, vy_cmd: f64, r_cmd: f64) -> (f64, f64) {
        let lateral = match self.regime(vx) {
            Regime::Hover => -self.drag() * vy_cmd + self.gains.speed * (vy_cmd - x[0]),
            Regime::Forward => 0.0,
        };
        let phi = ((vx * r_cmd + lateral) / G).clamp(-self.bank_limit, self.bank_limit);
        (phi, r_cmd)
    }

    /// One control period of the lateral axis from `x` at forward speed `vx` toward `vy_cmd` and
    /// `r_cmd`. When nothing lateral is asked for (no lateral speed, no coordinated bank) and bank,
    /// roll rate and lateral speed are all but gone, they snap to exact zero.
    pub fn step(&self, x: &Lateral, vx: f64, vy_cmd: f64, r_cmd: f64) -> Lateral {
        let (phi_ref, r_ref) = self.references(x, vx, vy_cmd, r_cmd);
        let i = self.node_index(vx);
        let node = match self.regime(vx) {
            Regime::Hover => &self.hover[i],
            Regime::Forward => &self.forward[i],
        };
        let mut next = node.phi * x + node.gamma * SVector::<f64, 2>::new(phi_ref, r_ref);
        let quiet = vy_cmd == 0.0 && vx * r_cmd == 0.0;
        if quiet
            && next[0].abs() <= super::response::SNAP_SPEED
            && next[1].abs() <= SNAP_ROLL_RATE
            && next[2].abs() <= SNAP_BANK
        {
            next[0] = 0.0;
            next[1] = 0.0;
            next[2] = 0.0;
        }
        next
    }

    /// The side force per lateral speed (1/s) in a steady sidestep: Y_v, plus the cyclic's own side
    /// force from holding off the speed-stability moment (delta_lat = -L_v vy / L_lat).
    fn drag(&self) -> f64 {
        let d = &self.derivatives;
        d.y_v - d.y_lat * d.l_v / d.l_lat
    }

    /// The attitude that holds `vy` and turn rate `r` steady at `vx` (a state from the wire starts
    /// there): no roll rate, and the bank that balances side force and the turn, within the limit.
    pub fn trim_bank(&self, vx: f64, vy: f64, r: f64) -> f64 {
        ((vx * r - self.drag() * vy) / G).clamp(-self.bank_limit, self.bank_limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The continuous closed loop integrated by RK4 at `dt / 1000`, the references held.
    fn rk4(a: &Matrix4, b: &Matrix42, x: &Lateral, u: &SVector<f64, 2>, dt: f64) -> Lateral {
        let f = |x: &Lateral| a * x + b * u;
        let h = dt / 1000.0;
        let mut x = *x;
        for _ in 0..1000 {
            let k1 = f(&x);
            let k2 = f(&(x + k1 * (h / 2.0)));
            let k3 = f(&(x + k2 * (h / 2.0)));
            let k4 = f(&(x + k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        x
    }

    #[test]
    fn zero_order_hold_matches_a_fine_step_integration() {
        let v = Vehicle::default();
        let gains = Gains::for_vehicle(&v);
        let x = Lateral::new(1.5, -0.2, 0.1, 0.05);
        let u = SVector::<f64, 2>::new(-0.15, 0.2);
        for (vx, regime) in [
            (0.0, Regime::Hover),
            (8.0, Regime::Hover),
            (15.0, Regime::Hover),
            (16.0, Regime::Forward),
            (30.0, Regime::Forward),
        ] {
            for (a, b) in [open_loop(&R_MAX_HOVER, vx), closed_loop(&R_MAX_HOVER, &gains, vx, regime)] {
                let (phi, gamma) = zero_order_hold(&a, &b, 0.2);
                let exact = phi * x + gamma * u;
                let fine = rk4(&a, &b, &x, &u, 0.2);
                assert!((exact - fine).amax() < 1e-9, "{vx} {regime:?}: {exact} vs {fine}");
            }
        }
    }

    #[test]
    fn every_scheduled_closed_loop_is_stable() {
        // The paper's vehicle and the suite's robot-sized one (2 m/s, transition at 1 m/s).
        for v in [Vehicle::default(), crate::suite::small_vehicle()] {
            let gains = Gains::for_vehicle(&v);
            for i in 0..=((v.vx_max / NODE_SPACING) as usize) {
                let vx = i as f64 * NODE_SPACING;
                let regime = if vx > v.transition_speed { Regime::Forward } else { Regime::Hover };
                let (a, _) = closed_loop(&R_MAX_HOVER, &gains, vx, regime);
                let worst = a.complex_eigenvalues().iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
                assert!(worst < -0.05, "{vx} m/s: eigenvalue real part {worst}");
            }
        }
    }

    /// Fly the lateral axis at `vx` from level for `seconds`, returning every state.
    fn fly(ss: &StateSpace, vx: f64, vy_cmd: f64, r_cmd: f64, seconds: f64) -> Vec<Lateral> {
        let mut x = Lateral::zeros();
        (0..(seconds / 0.2) as usize)
            .map(|_| {
                x = ss.step(&x, vx, vy_cmd, r_cmd);
                x
            })
            .collect()
    }

    #[test]
    fn at_hover_the_lateral_speed_settles_on_its_command_through_bank() {
        let v = Vehicle::default();
        let ss = StateSpace::new(&v, 0.2);
        let states = fly(&ss, 0.0, 3.0, 0.0, 30.0);
        let end = states.last().unwrap();
        // Within 0.1 % of 3 m/s, level again but for the bank that holds the drag (about 0.16 * 3 / g).
        assert!((end[0] - 3.0).abs() < 0.003, "{end}");
        assert!((end[2] - 0.154 * 3.0 / G).abs() < 0.005 && end[1].abs() < 1e-3 && end[3].abs() < 1e-6, "{end}");
        // The bank stays inside the limit (20 degrees) on the way; half the command after about tau_y.
        assert!(states.iter().all(|x| x[2].abs() <= v.bank_max + 0.01));
        let half = states.iter().position(|x| x[0] >= 1.5).unwrap() as f64 * 0.2;
        assert!(half > 1.0 && half < 4.0, "half way after {half} s");
    }

    #[test]
    fn at_speed_a_coordinated_turn_settles_on_its_rate_with_no_side_slip() {
        let v = Vehicle::default();
        let ss = StateSpace::new(&v, 0.2);
        let (vx, r) = (25.0, 0.1);
        let states = fly(&ss, vx, 0.0, r, 20.0);
        let end = states.last().unwrap();
        assert!((end[3] - r).abs() < 0.002, "turn rate {end}");
        // Side slip beta = vy / vx under 0.1 degrees at the end, under 2 degrees on the way in.
        assert!((end[0] / vx).abs() < 0.1f64.to_radians(), "{end}");
        assert!(states.iter().all(|x| (x[0] / vx).abs() < 2f64.to_radians()));
        // Banked for it: tan(phi) ~ phi = vx r / g = 0.255 rad.
        assert!((end[2] - vx * r / G).abs() < 0.005, "{end}");
    }

    #[test]
    fn with_nothing_asked_the_axis_snaps_onto_exact_rest() {
        let ss = StateSpace::new(&Vehicle::default(), 0.2);
        let mut x = Lateral::new(4.0, 0.3, -0.2, 0.0);
        let mut steps = 0;
        while x != Lateral::zeros() {
            x = ss.step(&x, 0.0, 0.0, 0.0);
            steps += 1;
            assert!(steps < 200, "{x}");
        }
    }
}
