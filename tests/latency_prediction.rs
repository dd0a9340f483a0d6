//! The latency predictor (beyond the paper, `src/latency.rs`) against an exact rigid-body propagation, the command
//! history a controller keeps, the latency's range, and the state's serialized form with and without a history.
use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::latency::{CommandHistory, IssuedCommand, MAX_LATENCY};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Measurement, Mission, DEFAULT_MISSION};
use nalgebra::{UnitQuaternion, Vector3};
use support::flight::record_ticks;
use support::RigidBody;

const STEP: f64 = 0.005;

/// The X8 without drag (the predictor's model has none): what the rigid body then flies is the model exactly.
fn dragless_x8() -> Airframe {
    let mut airframe = Airframe::x8();
    airframe.drag_coefficient = 0.0;
    airframe
}

fn controller(latency: f64) -> Controller {
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    Controller::new(
        &Gains::reference(ControllerKind::Funnel),
        &dragless_x8(),
        Some(&mission),
    )
    .unwrap()
    .with_latency(latency)
    .unwrap()
}

/// Tilted, climbing, turning and rolling: every term of the model at work.
fn manoeuvring(airframe: &Airframe) -> RigidBody {
    let mut body = RigidBody::new(airframe);
    body.position = Vector3::new(0.4, -0.3, -1.2);
    body.velocity = Vector3::new(1.2, -0.6, -0.4);
    body.attitude = UnitQuaternion::from_euler_angles(0.25, -0.18, 0.9);
    body.omega = Vector3::new(1.5, -0.8, 0.6);
    body
}

/// Three ticks of uneven thrusts, oldest first: net moments of ≈ 0.2–0.5 N·m about every axis.
const THRUSTS: [[f64; 8]; 3] = [
    [3.1, 2.2, 2.9, 2.0, 2.7, 2.4, 3.3, 1.9],
    [1.8, 3.4, 2.1, 3.0, 2.2, 3.1, 1.7, 3.2],
    [2.6, 2.6, 3.6, 1.5, 3.4, 1.6, 2.3, 2.8],
];

struct Gap {
    position: f64,
    velocity: f64,
    attitude: f64,
    omega: f64,
}

fn gap(a: &Measurement, b: &Measurement) -> Gap {
    let q = |m: &Measurement| {
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            m.quaternion[0],
            m.quaternion[1],
            m.quaternion[2],
            m.quaternion[3],
        ))
    };
    Gap {
        position: (a.position - b.position).norm(),
        velocity: (a.velocity - b.velocity).norm(),
        attitude: q(a).angle_to(&q(b)),
        omega: (a.omega - b.omega).norm(),
    }
}

/// The history the last `n` of [`THRUSTS`] leave, newest first, each acting for one tick.
fn history(c: &Controller, n: usize) -> CommandHistory {
    let commands: Vec<IssuedCommand> = THRUSTS[3 - n..]
        .iter()
        .rev()
        .map(|t| c.predictor().command(STEP, t))
        .collect();
    CommandHistory::from_slice(&commands)
}

/// The exact propagation: the rigid body at 2,000 substeps a tick flying the thrusts of the window, oldest first;
/// the first one for only `first` s (the window's start cuts into it).
fn exact(airframe: &Airframe, n: usize, first: f64) -> (Measurement, Measurement) {
    let offset = Vector3::from(airframe.marker_offset);
    let mut body = manoeuvring(airframe);
    let start = body.measurement_at(&offset);
    for (i, t) in THRUSTS[3 - n..].iter().enumerate() {
        let d = if i == 0 { first } else { STEP };
        body.advance(t, d, (2000.0 * d / STEP).round() as usize);
    }
    (start, body.measurement_at(&offset))
}

#[test]
fn the_prediction_follows_an_exact_rigid_body_propagation() {
    let airframe = dragless_x8();
    // (latency, commands in the window, how long the oldest of them acts in it)
    for (latency, n, first) in [
        (STEP, 1, STEP),
        (2.0 * STEP, 2, STEP),
        (3.0 * STEP, 3, STEP),
        (2.3 * STEP, 3, 0.3 * STEP),
    ] {
        let c = controller(latency);
        let (start, end) = exact(&airframe, n, first);
        let predicted = c.predictor().predict(&start, &history(&c, n));
        let off = gap(&predicted, &end);
        let moved = gap(&start, &end);
        eprintln!(
            "τ = {latency} s: predicted − exact: {:.2e} m, {:.2e} m/s, {:.2e} rad, {:.2e} rad/s (moved {:.2e} m, \
             {:.2e} m/s, {:.2e} rad, {:.2e} rad/s)",
            off.position, off.velocity, off.attitude, off.omega, moved.position, moved.velocity, moved.attitude,
            moved.omega
        );
        // Second order per command against a first-order reference at 2.5 µs: both well below a micrometre.
        assert!(
            off.position < 1e-6,
            "τ = {latency}: position off by {} m",
            off.position
        );
        assert!(
            off.velocity < 1e-6,
            "τ = {latency}: velocity off by {} m/s",
            off.velocity
        );
        assert!(
            off.attitude < 2e-7,
            "τ = {latency}: attitude off by {} rad",
            off.attitude
        );
        assert!(off.omega < 1e-7, "τ = {latency}: rate off by {} rad/s", off.omega);
        // The error is a small fraction of what the state moved, or the test would prove nothing.
        assert!(off.position < 1e-4 * moved.position && off.velocity < 1e-4 * moved.velocity);
        assert!(off.attitude < 1e-4 * moved.attitude && off.omega < 1e-4 * moved.omega);
    }
}

/// With the mixer's c_t instead of K_τ/K_ω the predicted yaw rate misses the exact one by what the 3.5× smaller
/// yaw moment leaves out: the vehicle effectiveness is what makes the prediction exact.
#[test]
fn the_prediction_uses_the_vehicle_yaw_moment_not_the_mixers() {
    let airframe = dragless_x8();
    let c = controller(2.0 * STEP);
    let (start, end) = exact(&airframe, 2, STEP);
    let mut mixer_view = airframe.clone();
    mixer_view.reaction_torque_coefficient = mixer_view.yaw_torque_coefficient;
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    let m = Controller::new(
        &Gains::reference(ControllerKind::Funnel),
        &mixer_view,
        Some(&mission),
    )
    .unwrap()
    .with_latency(2.0 * STEP)
    .unwrap();
    let exact_yaw_rate = (end.omega.z - start.omega.z).abs();
    let ours = gap(&c.predictor().predict(&start, &history(&c, 2)), &end);
    let mixers = gap(&m.predictor().predict(&start, &history(&m, 2)), &end);
    eprintln!(
        "rate off by {:.2e} (vehicle's K) and {:.2e} rad/s (mixer's c_t) of a yaw-rate change of {exact_yaw_rate:.2e}",
        ours.omega, mixers.omega
    );
    assert!(ours.omega < 1e-7, "{}", ours.omega);
    assert!(
        mixers.omega > 0.3 * exact_yaw_rate && mixers.omega > 100.0 * ours.omega,
        "mixer's c_t: off by {} rad/s of a yaw-rate change of {exact_yaw_rate}",
        mixers.omega
    );
}

/// Before the first command (and wherever the history does not reach) the body coasts: constant velocity of the
/// COM and constant rate; the marker is carried with the attitude.
#[test]
fn without_commands_the_prediction_coasts() {
    let airframe = dragless_x8();
    let offset = Vector3::from(airframe.marker_offset);
    let body = manoeuvring(&airframe);
    let tau = 0.02;
    let predicted = controller(tau)
        .predictor()
        .predict(&body.measurement_at(&offset), &CommandHistory::default());
    let attitude = body.attitude * UnitQuaternion::from_scaled_axis(body.omega * tau);
    let mut coasted = RigidBody::new(&airframe);
    coasted.position = body.position + body.velocity * tau;
    coasted.velocity = body.velocity;
    coasted.attitude = attitude;
    coasted.omega = body.omega;
    let off = gap(&predicted, &coasted.measurement_at(&offset));
    assert!(off.position < 1e-12 && off.velocity < 1e-12 && off.attitude < 1e-12 && off.omega == 0.0);
    let moved = gap(&predicted, &body.measurement_at(&offset));
    assert!(moved.position > 0.01 && moved.attitude > 0.01);
}

#[test]
fn the_history_holds_exactly_the_commands_that_reach_into_the_window() {
    let measurements = record_ticks(ControllerKind::Funnel, 12);
    // (latency, commands held once the flight is long enough)
    for (latency, held) in [
        (0.0, 0),
        (STEP, 1),
        (2.0 * STEP, 2),
        (1.5 * STEP, 2),
        (MAX_LATENCY, 10),
    ] {
        let mut c = controller(latency);
        for (k, m) in measurements.iter().enumerate() {
            let out = c.step(m, &ReferenceInput::Mission, STEP).unwrap();
            let commands = c.state().commands.commands();
            assert_eq!(commands.len(), held.min(k + 1), "τ = {latency}, after tick {k}");
            if let Some(newest) = commands.first() {
                assert_eq!(*newest, c.predictor().command(STEP, &out.motor_thrust));
                let [u1, ..] = c.mixer().forward(&out.motor_thrust);
                assert_eq!(newest.thrust, u1, "the collective thrust is the mixer's");
            }
            c.state().validate(&c).unwrap();
        }
        c.reset();
        assert!(c.state().commands.is_empty(), "reset clears the history");
    }
}

#[test]
fn a_latency_outside_its_range_is_refused_naming_it() {
    for bad in [-1e-3, MAX_LATENCY * 1.01, 1.0, f64::NAN, f64::INFINITY] {
        let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
        let err = Controller::new(
            &Gains::reference(ControllerKind::Funnel),
            &Airframe::x8(),
            Some(&mission),
        )
        .unwrap()
        .with_latency(bad)
        .expect_err(&format!("latency {bad} accepted"));
        assert_eq!(err.field, "latency");
        assert!(err.rule.contains(&format!("[0, {MAX_LATENCY}]")), "{err}");
    }
    assert_eq!(controller(MAX_LATENCY).latency(), MAX_LATENCY);
}

/// JSON leaves an empty history out, so a state without compensation serializes as before the field existed
/// (the golden digests hash that JSON); a non-empty one round-trips.
#[test]
fn the_state_json_has_commands_only_with_a_history() {
    let measurements = record_ticks(ControllerKind::Funnel, 5);
    for latency in [0.0, 2.0 * STEP] {
        let mut c = controller(latency);
        for m in &measurements {
            c.step(m, &ReferenceInput::Mission, STEP).unwrap();
        }
        let json = serde_json::to_value(c.state()).unwrap();
        assert_eq!(json.get("commands").is_some(), latency > 0.0, "{json}");
        let back: funnel_mrac::controller::ControllerState = serde_json::from_value(json).unwrap();
        assert_eq!(&back, c.state());
    }
}
