//! A rigid-body multirotor (no payload) built from an airframe file, for closed-loop tests and benchmark
//! recordings of the pipeline without the exudyn plant.
use funnel_mrac::controller::Measurement;
use funnel_mrac::Airframe;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Where the X8 recordings (golden digests, benchmarks) start the tracking point, NED, m: the reference's start
/// rounded to 1 mm, as it was before the airframe file gave −0.04925.
const X8_RECORDING_START: [f64; 3] = [0.0293, 0.0, -0.049];

pub struct RigidBody {
    pub mass: f64,
    pub inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    /// Per motor: physical (x, y) from the COM (FRD), spin, efficiency.
    motors: Vec<(f64, f64, f64, f64)>,
    reaction_arm: f64,
    drag: f64,
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub attitude: UnitQuaternion<f64>,
    pub omega: Vector3<f64>,
    /// An extra constant force in NED (a crude stand-in for a payload's weight).
    pub external_force: Vector3<f64>,
}

impl RigidBody {
    /// At rest, level, the tracking point at the airframe's initial marker position (the body point is the
    /// marker: the COM offset does not enter this model).
    pub fn new(airframe: &Airframe) -> Self {
        let inertia = Matrix3::from_fn(|i, j| airframe.inertia[i][j]);
        Self {
            mass: airframe.mass,
            inertia,
            inertia_inv: inertia
                .try_inverse()
                .expect("a valid airframe's inertia tensor is invertible"),
            motors: airframe
                .motors
                .iter()
                .map(|m| (m.position[0], m.position[1], f64::from(m.spin), m.efficiency))
                .collect(),
            reaction_arm: airframe.reaction_torque_coefficient,
            drag: airframe.drag_coefficient,
            position: Vector3::from(airframe.initial_marker_position),
            velocity: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
            external_force: Vector3::zeros(),
        }
    }

    /// The shipped X8 with the given mass, from the recordings' start point.
    pub fn x8(mass: f64) -> Self {
        let mut body = Self::new(&Airframe::x8());
        body.mass = mass;
        body.position = Vector3::from(X8_RECORDING_START);
        body
    }

    pub fn motor_count(&self) -> usize {
        self.motors.len()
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

    /// The measurement of the body point at `offset` (FRD, m, from the point `position` tracks): p + R·offset and
    /// v + R(ω × offset), as a tracking marker away from the COM reports them.
    pub fn measurement_at(&self, offset: &Vector3<f64>) -> Measurement {
        let q = self.attitude.quaternion();
        Measurement {
            position: self.position + self.attitude * offset,
            velocity: self.velocity + self.attitude * self.omega.cross(offset),
            quaternion: [q.w, q.i, q.j, q.k],
            omega: self.omega,
        }
    }

    /// Semi-implicit Euler over `h` in `substeps` pieces with the thrusts held.
    pub fn advance(&mut self, thrusts: &[f64], h: f64, substeps: usize) {
        assert_eq!(thrusts.len(), self.motors.len(), "one thrust per motor");
        let dt = h / substeps as f64;
        let mut force_body = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for (t, (x, y, s, efficiency)) in thrusts.iter().zip(self.motors.iter()) {
            let t = t * efficiency;
            let f = Vector3::new(0.0, 0.0, -t);
            force_body += f;
            torque +=
                Vector3::new(*x, *y, 0.0).cross(&f) + Vector3::new(0.0, 0.0, -s * self.reaction_arm * t);
        }
        for _ in 0..substeps {
            let r = self.attitude.to_rotation_matrix();
            let v_body = r.transpose() * self.velocity;
            let drag_body = Vector3::new(v_body.x, v_body.y, 0.0) * (-self.drag * v_body.norm());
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
