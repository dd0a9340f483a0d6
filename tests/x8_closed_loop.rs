//! The whole pipeline flying the lemniscate on a rigid-body X8: a check of signs and frames end to end.

use funnel_mrac::controller::{EtaCase, ReferenceInput};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use support::RigidBody;

struct Flight {
    max_error: f64,
    rms_error: f64,
    min_h: f64,
    max_user_error_after_transient: f64,
    cases: Vec<EtaCase>,
}

fn fly(kind: ControllerKind, extra_mass: f64, duration: f64) -> Flight {
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    let mut controller = Controller::new(&Gains::reference(kind), &Airframe::x8(), Some(&mission)).unwrap();
    let mut plant = RigidBody::x8(2.025);
    plant.external_force.z = extra_mass * 9.80665;
    let h = 0.005;
    let steps = (duration / h).round() as usize;
    let (mut max_error, mut sum_sq, mut min_h, mut max_user) = (0.0f64, 0.0, f64::INFINITY, 0.0f64);
    let mut cases = Vec::new();
    for k in 0..steps {
        let out = controller
            .step(&plant.measurement(), &ReferenceInput::Mission, h)
            .unwrap();
        let d = &out.diagnostics;
        assert!(
            out.motor_thrust.iter().all(|t| t.is_finite()),
            "non-finite thrust at tick {k}"
        );
        max_error = max_error.max(d.error_norm);
        sum_sq += d.error_norm * d.error_norm;
        min_h = min_h.min(d.constraint);
        if k as f64 * h > 3.0 {
            max_user = max_user.max(d.user_error_norm);
        }
        cases.push(d.eta_case);
        plant.advance(&out.motor_thrust, h, 5);
    }
    Flight {
        max_error,
        rms_error: (sum_sq / steps as f64).sqrt(),
        min_h,
        max_user_error_after_transient: max_user,
        cases,
    }
}

#[test]
fn funnel_flies_the_lemniscate_inside_the_funnel() {
    let f = fly(ControllerKind::Funnel, 0.0, 21.5);
    eprintln!(
        "funnel: max ‖e‖ {:.4}, rms {:.4}, min H {:.4}, max user error {:.3}",
        f.max_error, f.rms_error, f.min_h, f.max_user_error_after_transient
    );
    assert!(f.min_h > 0.0, "H must stay positive, min {}", f.min_h);
    assert!(f.max_user_error_after_transient < 0.5);
    assert!(f.cases.contains(&EtaCase::Nominal));
}

#[test]
fn classical_and_baseline_fly_the_lemniscate() {
    for kind in [ControllerKind::Classical, ControllerKind::Baseline] {
        let f = fly(kind, 0.0, 21.5);
        eprintln!("{kind:?}: max ‖e‖ {:.4}, rms {:.4}", f.max_error, f.rms_error);
        assert!(
            f.max_user_error_after_transient < 0.7,
            "{kind:?}: {}",
            f.max_user_error_after_transient
        );
        assert!(f.cases.iter().all(|c| *c == EtaCase::Inactive));
    }
}
