//! The step function's contract: bad input is refused and leaves the state untouched; the variants differ
//! exactly where they should; the optional e-modification pulls the gains toward zero.
use funnel_mrac::adaptive::AdaptiveLaw;
use funnel_mrac::config::{DeadZoneConfig, EModificationConfig, ProjectionConfig};
use funnel_mrac::controller::{
    AdaptiveGains, ControllerState, EtaCase, Measurement, ReferenceInput, StepError,
};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use nalgebra::{SMatrix, SVector, Vector3};

fn hover_measurement() -> Measurement {
    Measurement {
        position: Vector3::new(0.0293, 0.0, -0.049),
        velocity: Vector3::zeros(),
        quaternion: [1.0, 0.0, 0.0, 0.0],
        omega: Vector3::zeros(),
    }
}

fn mission_controller(kind: ControllerKind) -> Controller {
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    Controller::new(&Gains::reference(kind), &Airframe::x8(), Some(&mission)).unwrap()
}

#[test]
fn non_finite_measurements_are_refused_and_the_state_is_unchanged() {
    let mut controller = mission_controller(ControllerKind::Funnel);
    for _ in 0..50 {
        controller
            .step(&hover_measurement(), &ReferenceInput::Mission, 0.005)
            .unwrap();
    }
    let before = controller.state().clone();
    let mut cases: Vec<(&str, Measurement)> = Vec::new();
    let mut m = hover_measurement();
    m.position.x = f64::NAN;
    cases.push(("position.x", m));
    let mut m = hover_measurement();
    m.velocity.z = f64::INFINITY;
    cases.push(("velocity.z", m));
    let mut m = hover_measurement();
    m.omega.y = f64::NEG_INFINITY;
    cases.push(("omega.y", m));
    let mut m = hover_measurement();
    m.quaternion[2] = f64::NAN;
    cases.push(("quaternion.y", m));
    for (field, m) in cases {
        let err = controller.step(&m, &ReferenceInput::Mission, 0.005).unwrap_err();
        assert!(
            matches!(err, StepError::NonFinite { .. }),
            "{field}: expected NonFinite, got {err:?}"
        );
        assert!(
            err.to_string().contains(field),
            "the message names `{field}`: {err}"
        );
        assert_eq!(controller.state(), &before, "{field}: the state must not change");
    }
    let mut m = hover_measurement();
    m.quaternion = [0.5, 0.0, 0.0, 0.0];
    assert!(matches!(
        controller.step(&m, &ReferenceInput::Mission, 0.005),
        Err(StepError::BadQuaternion { .. })
    ));
    for h in [0.0, -0.005, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            controller.step(&hover_measurement(), &ReferenceInput::Mission, h),
            Err(StepError::BadStep { .. })
        ));
    }
    assert_eq!(controller.state(), &before);
    // A controller built without a mission refuses mission mode rather than inventing a trajectory.
    let mut external_only =
        Controller::new(&Gains::reference(ControllerKind::Funnel), &Airframe::x8(), None).unwrap();
    assert!(matches!(
        external_only.step(&hover_measurement(), &ReferenceInput::Mission, 0.005),
        Err(StepError::NoMission)
    ));
}

#[test]
fn evaluate_is_pure_and_step_commits_what_evaluate_computed() {
    let mut controller = mission_controller(ControllerKind::Funnel);
    let before = controller.state().clone();
    let (out, next) = controller
        .evaluate(&hover_measurement(), &ReferenceInput::Mission, 0.005)
        .unwrap();
    assert_eq!(controller.state(), &before);
    let stepped = controller
        .step(&hover_measurement(), &ReferenceInput::Mission, 0.005)
        .unwrap();
    assert_eq!(stepped, out);
    assert_eq!(controller.state(), &next);
    controller.reset();
    assert_eq!(controller.state(), &before);
}

/// Every number of `state` moved by a distinct small amount, so that no field equals the initial state's.
fn perturbed(state: &ControllerState) -> ControllerState {
    fn walk(v: &mut serde_json::Value, k: &mut usize) {
        match v {
            serde_json::Value::Number(n) => {
                *k += 1;
                *v = serde_json::json!(n.as_f64().unwrap() + 1e-4 * (1 + *k % 17) as f64);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(|x| walk(x, k)),
            serde_json::Value::Object(o) => o.values_mut().for_each(|x| walk(x, k)),
            _ => {}
        }
    }
    let mut value = serde_json::to_value(state).unwrap();
    walk(&mut value, &mut 0);
    serde_json::from_value(value).unwrap()
}

/// `step` writes the next state into a spare buffer that holds an older state: every field must be overwritten.
/// The state is restored from another run, every number perturbed, so that the spare buffer (still the initial
/// state) differs from it in every field; step's state must then be evaluate's next state, bitwise, every tick.
#[test]
fn step_commits_exactly_what_evaluate_computes_on_every_tick_of_every_law() {
    let measurement = |k: usize| {
        let mut m = hover_measurement();
        m.position.x += 0.02 * (0.05 * k as f64).sin();
        m.velocity.y = 0.1 * (0.03 * k as f64).cos();
        m.omega = Vector3::new(0.01, -0.02, 0.005) * (k % 7) as f64;
        m
    };
    for kind in [
        ControllerKind::Funnel,
        ControllerKind::Classical,
        ControllerKind::Baseline,
    ] {
        let mut other = mission_controller(kind);
        for k in 0..300 {
            other
                .step(&measurement(k), &ReferenceInput::Mission, 0.005)
                .unwrap();
        }
        let mut controller = mission_controller(kind);
        controller.set_state(perturbed(other.state()));
        for k in 300..400 {
            let m = measurement(k);
            let (out, next) = controller.evaluate(&m, &ReferenceInput::Mission, 0.005).unwrap();
            let stepped = controller.step(&m, &ReferenceInput::Mission, 0.005).unwrap();
            assert_eq!(stepped, out, "{kind:?} tick {k}: output");
            // Debug formatting prints every f64 exactly, so equal strings are equal bits (NaN included).
            assert_eq!(
                format!("{:?}", controller.state()),
                format!("{next:?}"),
                "{kind:?} tick {k}: state"
            );
        }
    }
}

/// `prepare` computes the tick without advancing the state; `commit` adopts exactly evaluate's next state, once,
/// and nothing after a refused prepare or a change of state in between.
#[test]
fn prepare_then_commit_is_evaluate_then_set_state() {
    let mut controller = mission_controller(ControllerKind::Funnel);
    for _ in 0..20 {
        controller
            .step(&hover_measurement(), &ReferenceInput::Mission, 0.005)
            .unwrap();
    }
    let before = controller.state().clone();
    let (out, next) = controller
        .evaluate(&hover_measurement(), &ReferenceInput::Mission, 0.005)
        .unwrap();
    let prepared = controller
        .prepare(&hover_measurement(), &ReferenceInput::Mission, 0.005)
        .unwrap();
    assert_eq!(prepared, out);
    assert_eq!(controller.state(), &before, "prepare must not advance the state");
    assert!(controller.commit());
    assert_eq!(controller.state(), &next);
    assert!(!controller.commit(), "a prepared state is adopted once");
    assert_eq!(controller.state(), &next);

    controller
        .prepare(&hover_measurement(), &ReferenceInput::Mission, 0.005)
        .unwrap();
    controller.set_state(before.clone());
    assert!(!controller.commit(), "set_state discards what was prepared");
    assert_eq!(controller.state(), &before);

    controller
        .prepare(&hover_measurement(), &ReferenceInput::Mission, 0.005)
        .unwrap();
    assert!(controller
        .prepare(&hover_measurement(), &ReferenceInput::Mission, -1.0)
        .is_err());
    assert!(!controller.commit(), "a refused prepare leaves nothing to commit");
    assert_eq!(controller.state(), &before);
}

#[test]
fn set_state_restores_a_run_bit_identically() {
    let mut a = mission_controller(ControllerKind::Funnel);
    for _ in 0..100 {
        a.step(&hover_measurement(), &ReferenceInput::Mission, 0.005)
            .unwrap();
    }
    let saved = a.state().clone();
    let mut b = mission_controller(ControllerKind::Funnel);
    b.set_state(saved);
    for k in 0..100 {
        let mut m = hover_measurement();
        m.position.z -= 0.001 * k as f64;
        let (oa, ob) = (
            a.step(&m, &ReferenceInput::Mission, 0.005).unwrap(),
            b.step(&m, &ReferenceInput::Mission, 0.005).unwrap(),
        );
        assert_eq!(oa, ob, "tick {k}");
    }
}

#[test]
fn the_variants_differ_only_where_they_should() {
    let mut funnel = mission_controller(ControllerKind::Funnel);
    let mut classical = mission_controller(ControllerKind::Classical);
    let mut baseline = mission_controller(ControllerKind::Baseline);
    let mut m = hover_measurement();
    m.position.x += 0.05;
    for _ in 0..200 {
        let f = funnel.step(&m, &ReferenceInput::Mission, 0.005).unwrap();
        let c = classical.step(&m, &ReferenceInput::Mission, 0.005).unwrap();
        let b = baseline.step(&m, &ReferenceInput::Mission, 0.005).unwrap();
        assert!(f.diagnostics.constraint < 1.0 && f.diagnostics.eta_case != EtaCase::Inactive);
        assert_eq!(c.diagnostics.constraint, 1.0, "classical: H ≡ 1");
        assert_eq!(c.diagnostics.weighted_error, 0.0, "classical: M = 0");
        assert_eq!(c.diagnostics.eta_case, EtaCase::Inactive);
        assert_eq!(
            b.diagnostics.mu_ad,
            Vector3::zeros(),
            "baseline: no adaptive term"
        );
        // Same reference model and the same error for the same measurement history.
        assert_eq!(f.diagnostics.x_ref, c.diagnostics.x_ref);
        assert_eq!(c.diagnostics.x_ref, b.diagnostics.x_ref);
    }
    let zero = AdaptiveLaw::<6, 3, 6>::zero_gains();
    assert_eq!(baseline.state().outer.gains, zero, "baseline: K̂ ≡ 0");
    assert_ne!(classical.state().outer.gains, zero, "classical adapts");
    assert_ne!(
        funnel.state().outer.gains,
        classical.state().outer.gains,
        "the funnel weighting matters"
    );
}

fn law(e_modification: bool) -> AdaptiveLaw<6, 3, 6> {
    AdaptiveLaw::new(
        "outer",
        &[10.0; 6],
        &[0.03, 0.03, 0.12],
        &[10.0; 6],
        &DeadZoneConfig { e0: 0.005, e1: 0.01 },
        &ProjectionConfig {
            alpha: 0.1,
            semi_axis_kx: 30.0,
            semi_axis_kr: 2.5,
            semi_axis_theta: 7.5,
        },
        &EModificationConfig {
            enabled: e_modification,
            sigma: 0.5,
        },
    )
    .unwrap()
}

#[test]
fn e_modification_pulls_every_gain_block_toward_zero() {
    let gains = AdaptiveGains {
        kx: SMatrix::<f64, 6, 3>::from_fn(|i, j| 0.3 * (i as f64 - 2.0) + 0.1 * j as f64),
        kr: SMatrix::<f64, 3, 3>::from_fn(|i, j| if i == j { 0.4 } else { -0.1 }),
        theta: SMatrix::<f64, 6, 3>::from_fn(|i, j| 0.2 - 0.05 * (i + j) as f64),
    };
    // Zero regressors isolate the leakage term; g ≠ 0 and the dead zone fully open.
    let (x, r, phi) = (
        SVector::<f64, 6>::zeros(),
        SVector::<f64, 3>::zeros(),
        SVector::<f64, 6>::zeros(),
    );
    let g = SMatrix::<f64, 1, 3>::new(0.3, -0.2, 0.5);
    let with = law(true).rates(&gains, &x, &r, &phi, &g, 1.0).rates;
    let without = law(false).rates(&gains, &x, &r, &phi, &g, 1.0).rates;
    assert_eq!(without, AdaptiveLaw::<6, 3, 6>::zero_gains());
    // d/dt ½‖K̂‖² = ⟨K̂, K̂̇⟩ < 0 for each block: the leakage shrinks the gains.
    assert!(gains.kx.dot(&with.kx) < 0.0, "K̂x pushed away from zero");
    assert!(gains.kr.dot(&with.kr) < 0.0, "K̂r pushed away from zero");
    assert!(gains.theta.dot(&with.theta) < 0.0, "Θ̂ pushed away from zero");
    // Exactly −Γσ‖g‖K̂ for K̂x (Γx = 10 I, σ = 0.5).
    let expected = gains.kx * (-10.0 * 0.5 * g.norm());
    assert!((with.kx - expected).abs().max() < 1e-12);
    // It rests with the adaptation inside the dead zone.
    let rested = law(true).rates(&gains, &x, &r, &phi, &g, 0.0).rates;
    assert_eq!(rested, AdaptiveLaw::<6, 3, 6>::zero_gains());
}

/// `advance` writes the blocks into the next gains one after the other; it must be exactly `rates` followed by the
/// Euler step and the confinement, also where the projection and the confinement act.
#[test]
fn advance_is_exactly_rates_then_euler_step_then_confinement() {
    for e_modification in [false, true] {
        let law = law(e_modification);
        let gains = AdaptiveGains {
            kx: SMatrix::<f64, 6, 3>::from_fn(|i, j| 4.0 * (i as f64 - 2.5) + 1.5 * j as f64),
            // Just outside its bound 2.5 (as a discrete step can leave it): the confinement pulls it back.
            kr: SMatrix::<f64, 3, 3>::from_fn(|i, j| if i == j { 1.45 } else { 0.2 }),
            theta: SMatrix::<f64, 6, 3>::from_fn(|i, j| 1.1 - 0.3 * (i + j) as f64),
        };
        let x = SVector::<f64, 6>::from_fn(|i, _| 0.7 - 0.4 * i as f64);
        let r = SVector::<f64, 3>::new(-3.0, 1.0, 30.0);
        let phi = SVector::<f64, 6>::from_fn(|i, _| 0.5 * i as f64 - 1.0);
        // With r, drives K̂r outward (also against the e-modification's pull), so its projection acts.
        let g = SMatrix::<f64, 1, 3>::new(-0.3, 2.0, -0.5);
        let h = 0.001;

        let rates = law.rates(&gains, &x, &r, &phi, &g, 0.8);
        let mut expected = gains.clone();
        expected.kx += rates.rates.kx * h;
        expected.kr += rates.rates.kr * h;
        expected.theta += rates.rates.theta * h;
        let [pkx, pkr, ptheta] = law.projections();
        let confined = [
            pkx.confine(expected.kx.as_mut_slice()),
            pkr.confine(expected.kr.as_mut_slice()),
            ptheta.confine(expected.theta.as_mut_slice()),
        ];

        // Whatever `next` held before is overwritten.
        let mut advanced = AdaptiveLaw::<6, 3, 6>::zero_gains();
        advanced.kr[(1, 2)] = f64::NAN;
        let flags = law.advance(&gains, &mut advanced, &x, &r, &phi, &g, 0.8, h);
        assert_eq!(flags, rates.projection);
        let bits = |m: &[f64]| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(advanced.kx.as_slice()), bits(expected.kx.as_slice()));
        assert_eq!(bits(advanced.kr.as_slice()), bits(expected.kr.as_slice()));
        assert_eq!(bits(advanced.theta.as_slice()), bits(expected.theta.as_slice()));
        // The case must exercise both corrections, or it proves nothing about them.
        assert!(
            flags.kx || flags.kr || flags.theta,
            "no projection acted: {flags:?}"
        );
        assert!(confined.iter().any(|c| *c), "no confinement acted");
    }
}
