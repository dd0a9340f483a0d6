//! The allocation law per airframe, saturation, command polynomial and the outer-loop safety mechanism.
use funnel_mrac::config::ControllerKind;
use funnel_mrac::mixer::Mixer;
use funnel_mrac::safety::SafetyMechanism;
use funnel_mrac::{Airframe, Gains, MotorValues};
use nalgebra::Vector3;
use proptest::prelude::*;

fn mixer(name: &str) -> Mixer {
    Mixer::new(&Airframe::shipped(name).unwrap()).unwrap()
}

/// The X8 allocation before the airframe file (src/mixer.rs at a7754bd): T_i = ⅛(u1 + Σ σ u/l), reference §2.3.
fn former_x8_allocation(u: [f64; 4]) -> [f64; 8] {
    const SIGNS: [[f64; 3]; 8] = [
        [1.0, -1.0, -1.0],
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, -1.0],
        [-1.0, 1.0, 1.0],
        [-1.0, -1.0, -1.0],
    ];
    let scaled = [u[1] / 0.108345, u[2] / 0.0881269, u[3] / 0.01];
    SIGNS.map(|s| 0.125 * (u[0] + s[0] * scaled[0] + s[1] * scaled[1] + s[2] * scaled[2]))
}

proptest! {
    #[test]
    fn allocation_round_trips_per_airframe_when_nothing_saturates(
        u1 in 5.0..80.0f64, u2 in -0.3..0.3f64, u3 in -0.3..0.3f64, u4 in -0.02..0.02f64,
    ) {
        for name in ["x8", "quad"] {
            let m = mixer(name);
            let thrusts = m.allocate([u1, u2, u3, u4]);
            prop_assert_eq!(thrusts.len(), m.motor_count());
            let back = m.forward(&thrusts);
            for (a, b) in back.iter().zip([u1, u2, u3, u4]) {
                prop_assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "{name}: {back:?}");
            }
            let inside = thrusts.iter().enumerate().all(|(i, t)| {
                let (lo, hi) = m.thrust_limits(i);
                (lo..=hi).contains(t)
            });
            if inside {
                prop_assert_eq!(m.saturate(&thrusts), thrusts);
            }
        }
    }

    #[test]
    fn x8_allocation_is_bit_identical_to_the_former_mixer(
        u1 in -100.0..100.0f64, u2 in -3.0..3.0f64, u3 in -3.0..3.0f64, u4 in -0.5..0.5f64,
    ) {
        let u = [u1, u2, u3, u4];
        let now = mixer("x8").allocate(u);
        for (a, b) in now.iter().zip(former_x8_allocation(u)) {
            prop_assert_eq!(a.to_bits(), b.to_bits(), "{:?}", u);
        }
    }

    #[test]
    fn saturation_clamps_every_motor(requested in proptest::array::uniform8(-50.0..50.0f64)) {
        let clamped = mixer("x8").saturate(&MotorValues::from_slice(&requested));
        for (c, r) in clamped.iter().zip(requested) {
            prop_assert!((0.6275..=10.625).contains(c));
            if (0.6275..=10.625).contains(&r) {
                prop_assert_eq!(*c, r);
            }
        }
    }
}

#[test]
fn x8_allocation_keeps_the_sign_of_zero() {
    let m = mixer("x8");
    for u in [
        [0.0, 0.0, 0.0, 0.0],
        [-0.0, -0.0, -0.0, -0.0],
        [-0.0, 0.0, -0.0, 0.0],
    ] {
        for (a, b) in m.allocate(u).iter().zip(former_x8_allocation(u)) {
            assert_eq!(a.to_bits(), b.to_bits(), "{u:?}");
        }
    }
}

#[test]
fn mixer_signs_follow_the_motor_table() {
    let m = mixer("x8");
    let roll = m.allocate([20.0, 0.1, 0.0, 0.0]);
    // Positive roll (FRD x) lifts the left motors 1, 2, 5, 6 more.
    assert!(roll[0] > roll[2] && roll[1] > roll[3] && roll[4] > roll[6] && roll[5] > roll[7]);
    let pitch = m.allocate([20.0, 0.0, 0.1, 0.0]);
    // Positive pitch (nose up) lifts the front motors 2, 3, 6, 7.
    assert!(pitch[1] > pitch[0] && pitch[2] > pitch[3] && pitch[5] > pitch[4] && pitch[6] > pitch[7]);
    let hover = m.allocate([8.0 * 2.482, 0.0, 0.0, 0.0]);
    assert!(hover.iter().all(|t| (t - 2.482).abs() < 1e-12));
}

/// QUAD.py's inverse mixer: rows (1/4, ±1/(4 l_y), ±1/(4 l_x), ±1/(4 c_t)) in its motor numbering.
#[test]
fn quad_allocation_is_the_reference_inverse_mixer() {
    let (l_x, l_y, c_t) = (0.0969022647597, 0.1107151963080, 0.01);
    let reference = [
        [0.25, 1.0 / (4.0 * l_y), -1.0 / (4.0 * l_x), -1.0 / (4.0 * c_t)],
        [0.25, 1.0 / (4.0 * l_y), 1.0 / (4.0 * l_x), 1.0 / (4.0 * c_t)],
        [0.25, -1.0 / (4.0 * l_y), 1.0 / (4.0 * l_x), -1.0 / (4.0 * c_t)],
        [0.25, -1.0 / (4.0 * l_y), -1.0 / (4.0 * l_x), 1.0 / (4.0 * c_t)],
    ];
    let m = mixer("quad");
    for k in 0..4 {
        let mut u = [0.0; 4];
        u[k] = 1.0;
        let t = m.allocate(u);
        for i in 0..4 {
            assert!(
                (t[i] - reference[i][k]).abs() < 1e-12 * reference[i][k].abs(),
                "motor {i}, input {k}"
            );
        }
    }
}

#[test]
fn command_polynomial_matches_the_reference_values_and_is_clamped() {
    let m = mixer("x8");
    assert!((m.command(0.3) - 0.0641).abs() < 5e-4);
    assert!((m.command(2.48) - 0.3589).abs() < 5e-4);
    assert!((m.command(9.5) - 0.9196).abs() < 5e-4);
    assert_eq!(m.command(10.625), 1.0);
    assert_eq!(m.command(0.0), 0.0);
}

fn safety() -> SafetyMechanism {
    SafetyMechanism::new(&Gains::reference(ControllerKind::Funnel).safety).unwrap()
}

#[test]
fn safety_passes_moderate_commands_unchanged() {
    let w = 2.025 * 9.80665;
    assert_eq!(safety().scale(&Vector3::new(3.0, -2.0, -4.0), w), 1.0);
    assert_eq!(safety().scale(&Vector3::new(0.001, 0.0, 0.0), w), 1.0);
}

#[test]
fn safety_scales_onto_each_constraint_boundary() {
    let w = 2.025 * 9.80665;
    let s = safety();
    // Thrust sphere: a huge climb command is scaled until ‖(tμx, tμy, tμz − W)‖ = 85 N.
    let up = Vector3::new(0.0, 0.0, -200.0);
    let t = s.scale(&up, w);
    assert!(((t * up.z - w).abs() - 85.0).abs() < 1e-9, "t = {t}");
    // Tilt cone: a sideways command is scaled to a 60° tilt.
    let side = Vector3::new(100.0, 0.0, 0.0);
    let t = s.scale(&side, w);
    let tilt = (t * side.x).atan2(w);
    assert!((tilt - 60f64.to_radians()).abs() < 1e-9, "tilt {tilt}");
    // No-free-fall plane: a steep descent command is limited to μz = 0.6·m̂g.
    let down = Vector3::new(0.0, 0.0, 30.0);
    let t = s.scale(&down, w);
    assert!((t * down.z - 0.6 * w).abs() < 1e-9);
}

proptest! {
    #[test]
    fn scaled_commands_satisfy_all_constraints(mx in -150.0..150.0f64, my in -150.0..150.0f64, mz in -150.0..150.0f64) {
        let w = 2.025 * 9.80665;
        let mu = Vector3::new(mx, my, mz);
        let t = safety().scale(&mu, w);
        prop_assert!(t > 0.0 && t <= 1.0);
        let m = mu * t;
        prop_assert!((m.x.powi(2) + m.y.powi(2) + (m.z - w).powi(2)).sqrt() <= 85.0 + 1e-9);
        let cone = ((m.x / 60f64.to_radians().tan()).powi(2) + (m.y / 60f64.to_radians().tan()).powi(2)).sqrt();
        prop_assert!(w - m.z >= cone - 1e-9);
        prop_assert!(m.z <= 0.6 * w + 1e-9);
    }
}
