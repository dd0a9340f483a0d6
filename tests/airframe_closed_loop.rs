//! Every shipped airframe, under every law, hovers and flies the first 5 s of the mission on the rigid-body plant
//! built from the same airframe file: the allocation, the motor count and the gains per airframe end to end.
//! (5 s, not 2: the reference's GA rotational gains of config/gains/quad/README.md diverge only at 2.6 s.)

use funnel_mrac::controller::{ExternalReference, ReferenceInput};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use nalgebra::Vector3;
use support::RigidBody;

const STEP: f64 = 0.005;
const KINDS: [ControllerKind; 3] = [
    ControllerKind::Funnel,
    ControllerKind::Classical,
    ControllerKind::Baseline,
];

struct Flight {
    /// Largest ‖p − p_user‖ over the last second, m.
    late_position_error: f64,
    /// Largest tilt, rad.
    max_tilt: f64,
    /// Mean applied thrust per motor over the last tick, N.
    final_thrusts: Vec<f64>,
}

fn fly(name: &str, kind: ControllerKind, reference: Option<ExternalReference>, seconds: f64) -> Flight {
    let airframe = Airframe::shipped(name).unwrap();
    let gains = Gains::shipped(name, kind).unwrap();
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    let mut controller = Controller::new(&gains, &airframe, Some(&mission)).unwrap();
    let mut plant = RigidBody::new(&airframe);
    let input = reference.map_or(ReferenceInput::Mission, ReferenceInput::External);
    let ticks = (seconds / STEP).round() as usize;
    let mut flight = Flight {
        late_position_error: 0.0,
        max_tilt: 0.0,
        final_thrusts: Vec::new(),
    };
    for k in 0..ticks {
        let out = controller
            .step(&plant.measurement(), &input, STEP)
            .unwrap_or_else(|e| panic!("{name} {kind:?}: tick {k} refused: {e}"));
        assert_eq!(out.motor_thrust.len(), airframe.motor_count());
        for (i, t) in out.motor_thrust.iter().enumerate() {
            let m = &airframe.motors[i];
            assert!(
                (m.thrust_min..=m.thrust_max).contains(t),
                "{name} {kind:?}: motor {i} thrust {t} at tick {k}"
            );
        }
        if (k as f64) * STEP >= seconds - 1.0 {
            let error = (plant.position - out.diagnostics.user.pos).norm();
            flight.late_position_error = flight.late_position_error.max(error);
        }
        let down = plant.attitude * Vector3::z();
        flight.max_tilt = flight.max_tilt.max(down.z.clamp(-1.0, 1.0).acos());
        flight.final_thrusts = out.motor_thrust.to_vec();
        plant.advance(&out.motor_thrust, STEP, 5);
    }
    flight
}

#[test]
fn every_airframe_hovers_under_every_law() {
    for name in ["x8", "quad"] {
        let airframe = Airframe::shipped(name).unwrap();
        let hold = ExternalReference {
            position: Vector3::from(airframe.initial_marker_position),
            ..ExternalReference::default()
        };
        for kind in KINDS {
            let f = fly(name, kind, Some(hold), 2.0);
            let share = airframe.mass * 9.80665 / airframe.motor_count() as f64;
            eprintln!(
                "{name} {kind:?} hover: late error {:.4} m, max tilt {:.4} rad, thrusts {:?} (m g / n = {share:.4} N)",
                f.late_position_error, f.max_tilt, f.final_thrusts
            );
            assert!(
                f.late_position_error < 0.01,
                "{name} {kind:?}: {}",
                f.late_position_error
            );
            assert!(f.max_tilt < 0.01, "{name} {kind:?}: tilt {}", f.max_tilt);
            for t in &f.final_thrusts {
                assert!(
                    (t - share).abs() < 0.02 * share,
                    "{name} {kind:?}: {t} vs {share}"
                );
            }
        }
    }
}

#[test]
fn every_airframe_flies_five_seconds_of_the_mission_under_every_law() {
    for name in ["x8", "quad"] {
        for kind in KINDS {
            let f = fly(name, kind, None, 5.0);
            eprintln!(
                "{name} {kind:?} mission: late error {:.4} m, max tilt {:.4} rad",
                f.late_position_error, f.max_tilt
            );
            assert!(
                f.late_position_error < 0.1,
                "{name} {kind:?}: {}",
                f.late_position_error
            );
            assert!(f.max_tilt < 0.4, "{name} {kind:?}: tilt {}", f.max_tilt);
        }
    }
}
