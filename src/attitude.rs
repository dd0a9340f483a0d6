//! Attitude kinematics (3-2-1 Euler, body FRD → NED) and the thrust/attitude reference extraction (reference §4).
use nalgebra::{Matrix3, Rotation3, Vector3};

/// Rotation body FRD → NED from a unit quaternion (w, x, y, z).
pub fn rotation_from_quaternion(q: &[f64; 4]) -> Matrix3<f64> {
    let [w, x, y, z] = *q;
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// (φ, θ, ψ) of R = R_z(ψ)R_y(θ)R_x(φ).
pub fn euler_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)].atan2(r[(2, 2)]),
        (-r[(2, 0)]).clamp(-1.0, 1.0).asin(),
        r[(1, 0)].atan2(r[(0, 0)]),
    )
}

/// Wraps an angle to [−π, π).
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::PI;
    (angle + PI).rem_euclid(2.0 * PI) - PI
}

/// J(φ, θ) of ω = J·η̇ (body rates from Euler-angle rates).
pub fn euler_rate_matrix(attitude: &Vector3<f64>) -> Matrix3<f64> {
    let (sphi, cphi) = attitude.x.sin_cos();
    let (stheta, ctheta) = attitude.y.sin_cos();
    Matrix3::new(
        1.0,
        0.0,
        -stheta,
        0.0,
        cphi,
        sphi * ctheta,
        0.0,
        -sphi,
        cphi * ctheta,
    )
}

/// dJ/dt for the Euler-angle rates η̇.
pub fn euler_rate_matrix_derivative(attitude: &Vector3<f64>, rates: &Vector3<f64>) -> Matrix3<f64> {
    let (sphi, cphi) = attitude.x.sin_cos();
    let (stheta, ctheta) = attitude.y.sin_cos();
    let (dphi, dtheta) = (rates.x, rates.y);
    Matrix3::new(
        0.0,
        0.0,
        -ctheta * dtheta,
        0.0,
        -sphi * dphi,
        cphi * ctheta * dphi - sphi * stheta * dtheta,
        0.0,
        -cphi * dphi,
        -sphi * ctheta * dphi - cphi * stheta * dtheta,
    )
}

/// Total thrust u1 and the roll/pitch references that align −z_body with d = (μx, μy, μz − m̂g),
/// in the reference's geometric form (PYC `computeU1RollPitchRef`).
pub fn thrust_and_tilt_reference(mu: &Vector3<f64>, weight: f64, yaw_ref: f64) -> (f64, f64, f64) {
    let d = Vector3::new(mu.x, mu.y, mu.z - weight);
    let v1 = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_ref).inverse() * d;
    let pitch_ref = (-v1.x).atan2(-v1.z);
    let v2 = Rotation3::from_axis_angle(&Vector3::y_axis(), pitch_ref).inverse() * v1;
    let roll_ref = v2.y.atan2(-v2.z);
    (d.norm(), roll_ref, pitch_ref)
}
