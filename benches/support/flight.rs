//! A recorded closed-loop flight: the measurement sequence every controller-step benchmark replays.
//!
//! Timing a step on one frozen measurement would let the adaptive gains and η drift into states a real
//! flight never visits (projection pinned on, η at a bound) and measure the wrong branch mix. So the
//! benchmarks replay what the controller saw while flying the lemniscate on a rigid-body X8 under its own
//! control; the same file is included (by `#[path]`) by the criterion bench and the C-ABI harness so both
//! time exactly the same sequence of ticks.
#![allow(dead_code)]

use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::{Controller, ControllerKind, Gains, Measurement, Mission, DEFAULT_MISSION};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Controller and communication step of the paper's setup, s.
pub const STEP: f64 = 0.005;
/// The lemniscate mission's horizon, s.
pub const HORIZON: f64 = 21.5;

/// Motor (x, y) in FRD relative to the COM, and spin sign (reference §2.2).
const MOTORS: [(f64, f64, f64); 8] = [
    (-0.087606, -0.108592, 1.0),
    (0.088127, -0.108345, -1.0),
    (0.087606, 0.108592, 1.0),
    (-0.088127, 0.108345, -1.0),
    (-0.087606, -0.108592, -1.0),
    (0.088127, -0.108345, 1.0),
    (0.087606, 0.108592, -1.0),
    (-0.088127, 0.108345, 1.0),
];
const REACTION_ARM: f64 = 0.03529;
const DRAG: f64 = 0.05488;
const GRAVITY: f64 = 9.80665;
const MASS: f64 = 2.025;
/// Semi-implicit Euler substeps per controller step: enough for a smooth, stable rigid-body flight.
const SUBSTEPS: usize = 5;

/// The X8 as one rigid body; only good enough to produce a realistic measurement sequence.
struct RigidX8 {
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    attitude: UnitQuaternion<f64>,
    omega: Vector3<f64>,
}

impl RigidX8 {
    fn new() -> Self {
        let inertia = Matrix3::new(
            0.0227199,
            -6.557e-6,
            -1.003498e-3,
            -6.557e-6,
            0.0220205,
            5.658e-6,
            -1.003498e-3,
            5.658e-6,
            0.0161469,
        );
        Self {
            inertia,
            inertia_inv: inertia
                .try_inverse()
                .expect("the X8 inertia tensor is invertible"),
            position: Vector3::new(0.0293, 0.0, -0.049),
            velocity: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
        }
    }

    fn measurement(&self) -> Measurement {
        let q = self.attitude.quaternion();
        Measurement {
            position: self.position,
            velocity: self.velocity,
            quaternion: [q.w, q.i, q.j, q.k],
            omega: self.omega,
        }
    }

    fn advance(&mut self, thrusts: &[f64; 8], h: f64) {
        let dt = h / SUBSTEPS as f64;
        let mut force_body = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for (t, (x, y, spin)) in thrusts.iter().zip(MOTORS.iter()) {
            let f = Vector3::new(0.0, 0.0, -t);
            force_body += f;
            torque += Vector3::new(*x, *y, 0.0).cross(&f) + Vector3::new(0.0, 0.0, -spin * REACTION_ARM * t);
        }
        for _ in 0..SUBSTEPS {
            let r = self.attitude.to_rotation_matrix();
            let v_body = r.transpose() * self.velocity;
            let drag_body = Vector3::new(v_body.x, v_body.y, 0.0) * (-DRAG * v_body.norm());
            let force = r * (force_body + drag_body) + Vector3::new(0.0, 0.0, MASS * GRAVITY);
            self.velocity += force / MASS * dt;
            self.position += self.velocity * dt;
            let omega_dot = self.inertia_inv * (torque - self.omega.cross(&(self.inertia * self.omega)));
            self.omega += omega_dot * dt;
            self.attitude *= UnitQuaternion::from_scaled_axis(self.omega * dt);
        }
    }
}

/// The reference gains of `kind` with the shipped lemniscate mission.
pub fn reference_controller(kind: ControllerKind) -> Controller {
    let mission = Mission::from_json_str(DEFAULT_MISSION).expect("the shipped mission parses");
    Controller::new(&Gains::reference(kind), Some(&mission)).expect("the reference gains are valid")
}

/// Ticks of the whole mission.
pub fn mission_ticks() -> usize {
    (HORIZON / STEP).round() as usize
}

/// Flies the lemniscate once under `kind` and returns the measurement seen at each of its ticks.
///
/// Panics if the flight fails: a benchmark of a controller that cannot fly its mission means nothing.
pub fn record(kind: ControllerKind) -> Vec<Measurement> {
    record_ticks(kind, mission_ticks())
}

/// The first `ticks` ticks of the recorded flight (a short replay for smoke tests and instruction counts).
pub fn record_ticks(kind: ControllerKind, ticks: usize) -> Vec<Measurement> {
    let mut controller = reference_controller(kind);
    let mut plant = RigidX8::new();
    let mut out = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let m = plant.measurement();
        let step = controller
            .step(&m, &ReferenceInput::Mission, STEP)
            .unwrap_or_else(|e| panic!("{kind:?} refused tick {k} of the recording flight: {e}"));
        out.push(m);
        plant.advance(&step.motor_thrust, STEP);
    }
    let last = out.last().expect("at least one tick");
    assert!(
        last.position.iter().all(|x| x.is_finite() && x.abs() < 50.0),
        "{kind:?}: the recording flight diverged (final position {:?})",
        last.position
    );
    out
}
