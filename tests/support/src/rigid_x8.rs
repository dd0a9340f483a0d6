//! A rigid-body X8 (no payload) for closed-loop tests and benchmark recordings of the pipeline without the
//! exudyn plant.
use funnel_mrac::controller::Measurement;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Motor (x, y) positions in FRD relative to the COM and spin signs, reference §2.2.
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

pub struct RigidX8 {
    pub mass: f64,
    pub inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub attitude: UnitQuaternion<f64>,
    pub omega: Vector3<f64>,
    /// An extra constant force in NED (a crude stand-in for a payload's weight).
    pub external_force: Vector3<f64>,
}

impl RigidX8 {
    pub fn new(mass: f64) -> Self {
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
            mass,
            inertia,
            inertia_inv: inertia
                .try_inverse()
                .expect("the X8 inertia tensor is invertible"),
            // The reference's start: tracking point at NED (0.0293, 0, −0.049) m.
            position: Vector3::new(0.0293, 0.0, -0.049),
            velocity: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
            external_force: Vector3::zeros(),
        }
    }

    pub fn measurement(&self) -> Measurement {
        let q = self.attitude.quaternion();
        Measurement {
            position: self.position,
            velocity: self.velocity,
            quaternion: [q.w, q.i, q.j, q.k],
            omega: self.omega,
        }
    }

    /// Semi-implicit Euler over `h` in `substeps` pieces with the thrusts held.
    pub fn advance(&mut self, thrusts: &[f64; 8], h: f64, substeps: usize) {
        let dt = h / substeps as f64;
        let mut force_body = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for (t, (x, y, s)) in thrusts.iter().zip(MOTORS.iter()) {
            let f = Vector3::new(0.0, 0.0, -t);
            force_body += f;
            torque += Vector3::new(*x, *y, 0.0).cross(&f) + Vector3::new(0.0, 0.0, -s * REACTION_ARM * t);
        }
        for _ in 0..substeps {
            let r = self.attitude.to_rotation_matrix();
            let v_body = r.transpose() * self.velocity;
            let drag_body = Vector3::new(v_body.x, v_body.y, 0.0) * (-DRAG * v_body.norm());
            let force = r * (force_body + drag_body)
                + Vector3::new(0.0, 0.0, self.mass * 9.80665)
                + self.external_force;
            self.velocity += force / self.mass * dt;
            self.position += self.velocity * dt;
            let omega_dot = self.inertia_inv * (torque - self.omega.cross(&(self.inertia * self.omega)));
            self.omega += omega_dot * dt;
            self.attitude *= UnitQuaternion::from_scaled_axis(self.omega * dt);
        }
    }
}
