//! A restored controller state is validated before the controller adopts it (issue 11 finding 6): every
//! state a flight reaches passes, and each broken invariant is refused naming the quantity and the rule,
//! leaving the controller's own state untouched.
use funnel_mrac::controller::{ControllerState, ReferenceInput};
use funnel_mrac::latency::{CommandHistory, IssuedCommand};
use funnel_mrac::{Controller, ControllerKind};
use support::flight::{record_ticks, reference_controller};

/// The controller after `ticks` ticks of the recorded rigid-body flight.
fn flown(kind: ControllerKind, ticks: usize) -> Controller {
    let mut controller = reference_controller(kind);
    for m in record_ticks(kind, ticks) {
        controller.step(&m, &ReferenceInput::Mission, 0.005).unwrap();
    }
    controller
}

/// `forge` applied to a flown state must be refused naming `quantity`, with `rule` in the message.
fn assert_refused(
    controller: &mut Controller,
    forge: impl Fn(&mut ControllerState),
    quantity: &str,
    rule: &str,
) {
    let before = controller.state().clone();
    let mut forged = before.clone();
    forge(&mut forged);
    let err = controller
        .restore_state(forged)
        .expect_err(&format!("a state with a broken `{quantity}` was adopted"));
    assert_eq!(err.quantity, quantity, "{err}");
    assert!(err.to_string().contains(rule), "expected {rule:?} in: {err}");
    assert_eq!(
        controller.state(),
        &before,
        "a refused state must leave the controller's own"
    );
}

#[test]
fn every_state_of_a_flight_validates() {
    for kind in [
        ControllerKind::Funnel,
        ControllerKind::Classical,
        ControllerKind::Baseline,
    ] {
        let mut controller = reference_controller(kind);
        for (k, m) in record_ticks(kind, 400).iter().enumerate() {
            controller
                .state()
                .validate(&controller)
                .unwrap_or_else(|e| panic!("{kind:?} tick {k}: {e}"));
            controller.step(m, &ReferenceInput::Mission, 0.005).unwrap();
        }
        let state = controller.state().clone();
        controller.restore_state(state.clone()).unwrap();
        assert_eq!(controller.state(), &state);
    }
}

#[test]
fn eta_outside_its_bounds_or_missing_is_refused() {
    let mut c = flown(ControllerKind::Funnel, 100);
    let f = c.funnel().unwrap().clone();
    let (lo, hi) = (f.eta_lower, f.eta_upper);
    assert_refused(
        &mut c,
        |s| s.eta = Some(hi * (1.0 + 1e-9)),
        "eta",
        "must lie in [√delta1",
    );
    assert_refused(
        &mut c,
        |s| s.eta = Some(lo * (1.0 - 1e-9)),
        "eta",
        "must lie in [√delta1",
    );
    assert_refused(&mut c, |s| s.eta = Some(1e200), "eta", "must lie in");
    assert_refused(&mut c, |s| s.eta = Some(f64::NAN), "eta", "must be finite");
    assert_refused(&mut c, |s| s.eta = None, "eta", "is missing");
    // Both bounds themselves are states the η law reaches (advance_eta clamps onto them).
    for eta in [lo, hi] {
        let mut s = c.state().clone();
        s.eta = Some(eta);
        s.validate(&c).unwrap();
    }
    let mut classical = flown(ControllerKind::Classical, 10);
    assert_refused(
        &mut classical,
        |s| s.eta = Some(0.5),
        "eta",
        "must be absent for controller = classical",
    );
}

#[test]
fn adaptive_gains_outside_their_projection_sets_are_refused() {
    let mut c = flown(ControllerKind::Funnel, 100);
    let outer = c.outer_params().law.projections().map(|p| p.semi_axis());
    let inner = c.inner_params().law.projections().map(|p| p.semi_axis());
    // One entry at 1.001 × the semi-axis puts the block's norm outside the ball, whatever the others are.
    assert_refused(
        &mut c,
        |s| s.outer.gains.kx[(0, 0)] = 1.001 * outer[0],
        "outer.gains.kx",
        "projection set",
    );
    assert_refused(
        &mut c,
        |s| s.outer.gains.kr[(2, 1)] = -1.001 * outer[1],
        "outer.gains.kr",
        "projection set",
    );
    assert_refused(
        &mut c,
        |s| s.outer.gains.theta[(5, 2)] = 1.001 * outer[2],
        "outer.gains.theta",
        "projection set",
    );
    assert_refused(
        &mut c,
        |s| s.inner.gains.kx[(1, 1)] = 1.001 * inner[0],
        "inner.gains.kx",
        "projection set",
    );
    assert_refused(
        &mut c,
        |s| s.inner.gains.kr[(0, 2)] = 1.001 * inner[1],
        "inner.gains.kr",
        "projection set",
    );
    assert_refused(
        &mut c,
        |s| s.inner.gains.theta[(3, 0)] = 1.001 * inner[2],
        "inner.gains.theta",
        "projection set",
    );
    assert_refused(
        &mut c,
        |s| s.outer.gains.kx[(4, 0)] = f64::INFINITY,
        "outer.gains.kx",
        "entry 4 is inf",
    );
    // On the sphere itself, where confine() puts a block that overshot: accepted.
    let mut s = c.state().clone();
    let n = s.outer.gains.kx.norm();
    s.outer.gains.kx *= outer[0] / n;
    s.validate(&c).unwrap();
}

#[test]
fn non_finite_values_and_a_negative_time_are_refused() {
    let mut c = flown(ControllerKind::Funnel, 100);
    assert_refused(&mut c, |s| s.time = -0.005, "time", "must be >= 0");
    assert_refused(&mut c, |s| s.time = f64::INFINITY, "time", "must be finite");
    assert_refused(
        &mut c,
        |s| s.outer.x_ref[3] = f64::NAN,
        "outer.x_ref",
        "entry 3 is NaN",
    );
    assert_refused(
        &mut c,
        |s| s.outer.command_integral[0] = f64::NEG_INFINITY,
        "outer.command_integral",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.outer.previous_error.as_mut().unwrap()[5] = f64::NAN,
        "outer.previous_error",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.lambda_sat_eigenvector = Some([f64::NAN; 6].into()),
        "lambda_sat_eigenvector",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.inner.rate_ref[2] = f64::INFINITY,
        "inner.rate_ref",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.inner.angle_error_integral[1] = f64::NAN,
        "inner.angle_error_integral",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.inner.rate_ref_integral[0] = f64::NAN,
        "inner.rate_ref_integral",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.inner.rate_error_integral[0] = f64::NAN,
        "inner.rate_error_integral",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.roll_ref_differentiator.x2 = f64::NAN,
        "roll_ref_differentiator.x2",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.pitch_ref_differentiator.x1 = f64::NAN,
        "pitch_ref_differentiator.x1",
        "finite",
    );
    assert_refused(&mut c, |s| s.held_yaw = f64::INFINITY, "held_yaw", "finite");
    assert_refused(
        &mut c,
        |s| s.yaw_shaper.offset[1] = f64::NAN,
        "yaw_shaper.offset",
        "finite",
    );
    assert_refused(
        &mut c,
        |s| s.yaw_shaper.previous.as_mut().unwrap().value[2] = f64::NAN,
        "yaw_shaper.previous.value",
        "finite",
    );
}

/// A command history the declared latency cannot have left (latency compensation, beyond the paper), or one
/// with a non-finite or empty command, is refused.
#[test]
fn a_command_history_inconsistent_with_the_latency_is_refused() {
    let kind = ControllerKind::Funnel;
    let measurements = record_ticks(kind, 20);
    let mut compensated = reference_controller(kind).with_latency(0.01).unwrap();
    for m in &measurements {
        compensated.step(m, &ReferenceInput::Mission, 0.005).unwrap();
    }
    let history = compensated.state().commands;
    assert_eq!(history.commands().len(), 2);
    let mut plain = flown(kind, 20);
    assert_refused(
        &mut plain,
        |s| s.commands = history,
        "commands",
        "must be empty: no latency is declared (latency = 0)",
    );
    let mut longer = history.commands().to_vec();
    longer.push(longer[1]);
    assert_refused(
        &mut compensated,
        |s| s.commands = CommandHistory::from_slice(&longer),
        "commands",
        "holds command 2 although the 2 newer ones already cover the declared latency 0.01 s",
    );
    let forged = |f: fn(&mut IssuedCommand)| {
        let mut commands = history.commands().to_vec();
        f(&mut commands[1]);
        CommandHistory::from_slice(&commands)
    };
    for (forge, quantity, rule) in [
        (
            forged(|c| c.thrust = f64::NAN),
            "commands[1].thrust",
            "must be finite",
        ),
        (
            forged(|c| c.moment.z = f64::INFINITY),
            "commands[1].moment",
            "entry 2 is inf",
        ),
        (
            forged(|c| c.duration = 0.0),
            "commands[1].duration",
            "must be a finite tick length > 0 s",
        ),
        (
            forged(|c| c.duration = f64::NAN),
            "commands[1].duration",
            "must be a finite tick length > 0 s",
        ),
    ] {
        assert_refused(&mut compensated, |s| s.commands = forge, quantity, rule);
    }
    // Shorter than the window (the first τ of a run) is a state a flight reaches.
    let mut s = compensated.state().clone();
    s.commands = CommandHistory::from_slice(&history.commands()[..1]);
    s.validate(&compensated).unwrap();
}
