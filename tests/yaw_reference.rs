//! The yaw reference the controller tracks (issue 12): `smooth` (default) never steps, in value, rate or
//! acceleration; `tangent_step` is the reference simulator's rule (§10.4) bit for bit.
use std::f64::consts::PI;

use funnel_mrac::attitude::wrap_angle;
use funnel_mrac::controller::{ExternalReference, Measurement, ReferenceInput};
use funnel_mrac::trajectory::{Mission, Trajectory};
use funnel_mrac::yaw::{mission_sample, YawShaperState};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, YawReference, DEFAULT_MISSION};
use nalgebra::Vector3;

const DT: f64 = 0.005;
const HORIZON_TICKS: usize = 4300; // 21.5 s at 200 Hz

fn gains(yaw: YawReference) -> Gains {
    let mut g = Gains::reference(ControllerKind::Classical);
    g.yaw_reference = yaw;
    g
}

fn at_rest(yaw: f64) -> Measurement {
    let (s, c) = (0.5 * yaw).sin_cos();
    Measurement {
        position: Vector3::zeros(),
        velocity: Vector3::zeros(),
        quaternion: [c, 0.0, 0.0, s],
        omega: Vector3::zeros(),
    }
}

/// (ψ, ψ̇, ψ̈) of the reference the controller used on each tick. The measurement is held at rest: the yaw
/// reference depends on it only through the initial yaw.
fn yaw_series(controller: &mut Controller, refs: &[ReferenceInput], initial_yaw: f64) -> Vec<[f64; 3]> {
    refs.iter()
        .map(|r| {
            let u = controller
                .step(&at_rest(initial_yaw), r, DT)
                .unwrap()
                .diagnostics
                .user;
            [u.yaw, u.yaw_rate, u.yaw_acc]
        })
        .collect()
}

/// The mission's yaw reference over `ticks` ticks from rest at yaw 0, by the controller's own steps
/// (milliseconds, where the whole controller takes seconds in a debug build).
fn mission_series(mission: &Mission, yaw: YawReference, ticks: usize) -> Vec<[f64; 3]> {
    let traj = Trajectory::from_mission(mission).unwrap();
    let (mut held, mut shaper, mut t) = (0.0, YawShaperState::default(), 0.0);
    (0..ticks)
        .map(|_| {
            let (mut u, kind) = mission_sample(&traj, t, &mut held);
            yaw.apply(&mut shaper, &mut u, kind, 0.0, DT);
            t += DT; // as the controller's clock advances
            [u.yaw, u.yaw_rate, u.yaw_acc]
        })
        .collect()
}

#[test]
fn the_controller_tracks_that_reference() {
    let mission = lemniscate();
    for yaw in [YawReference::Smooth, YawReference::TangentStep] {
        let mut c = Controller::new(&gains(yaw), &Airframe::x8(), Some(&mission)).unwrap();
        assert_eq!(c.yaw_reference(), yaw);
        let used = yaw_series(&mut c, &[ReferenceInput::Mission; 400], 0.0);
        assert_eq!(used, mission_series(&mission, yaw, 400), "{}", yaw.name());
    }
}

/// Largest |change per tick| of component `i`, and the tick where it ends (angles wrapped).
fn largest_step(series: &[[f64; 3]], i: usize) -> (f64, usize) {
    series
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            let d = w[1][i] - w[0][i];
            (if i == 0 { wrap_angle(d) } else { d }.abs(), k + 1)
        })
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

fn lemniscate() -> Mission {
    Mission::from_json_str(DEFAULT_MISSION).unwrap()
}

#[test]
fn default_is_smooth() {
    assert_eq!(
        Gains::reference(ControllerKind::Funnel).yaw_reference,
        YawReference::Smooth
    );
    let json: serde_json::Value = serde_json::to_value(YawReference::TangentStep).unwrap();
    assert_eq!(json, "tangent_step");
}

#[test]
fn tangent_step_is_the_reference_rule_bit_for_bit() {
    let mission = lemniscate();
    let traj = Trajectory::from_mission(&mission).unwrap();
    let series = mission_series(&mission, YawReference::TangentStep, HORIZON_TICKS);
    let (mut held, mut t) = (0.0, 0.0);
    for (k, s) in series.iter().enumerate() {
        let r = traj.sample(t, &mut held);
        assert_eq!(*s, [r.yaw, r.yaw_rate, r.yaw_acc], "tick {k}");
        t += DT; // as the controller's clock advances
    }
    // Today's kick: the step at tick 3 (t = 0.015 s).
    let (step, k) = largest_step(&series, 0);
    assert_eq!(k, 3);
    assert!((step - 0.1106).abs() < 5e-4, "step {step}");
}

#[test]
fn smooth_never_changes_faster_than_the_lemniscate_heading_itself() {
    let mission = lemniscate();
    let smooth = mission_series(&mission, YawReference::Smooth, HORIZON_TICKS);
    let tangent = mission_series(&mission, YawReference::TangentStep, HORIZON_TICKS);
    // The trajectory's own heading rate: the tangent's largest per-tick change away from its hold switches.
    let own = tangent[3..4030]
        .windows(2)
        .map(|w| wrap_angle(w[1][0] - w[0][0]).abs())
        .fold(0.0, f64::max);
    let (own_rate, own_k) = largest_step(&tangent[3..4030], 1);
    println!(
        "own heading change {own:.6} rad/tick; peak rate change {own_rate:.4} at tick {}",
        own_k + 3
    );
    let (step, k) = largest_step(&smooth, 0);
    println!(
        "smooth: largest change {step:.6} rad at tick {k} (t = {:.3} s)",
        k as f64 * DT
    );
    assert!(
        own < 0.0126 && own > 0.0124,
        "the lemniscate heading's own 0.0125 rad/tick, found {own}"
    );
    assert!(
        step <= own,
        "smooth {step} rad/tick at tick {k} > the heading's own {own}"
    );
    assert!(
        (k as f64 * DT - 2.57).abs() < 0.05,
        "largest change at t = {} s",
        k as f64 * DT
    );
    // Rate and acceleration are continuous too: no tick changes them more than the tangent's own C² part.
    let (rate_step, kr) = largest_step(&smooth, 1);
    let (acc_step, ka) = largest_step(&smooth, 2);
    let (own_acc, _) = largest_step(&tangent[3..4030], 2);
    println!("smooth: rate step {rate_step:.4} at {kr}, acc step {acc_step:.3} at {ka} (own {own_acc:.3})");
    assert!(
        rate_step <= own_rate,
        "rate step {rate_step} at tick {kr} > own {own_rate}"
    );
    assert!(
        acc_step <= own_acc,
        "acc step {acc_step} at tick {ka} > own {own_acc}"
    );
    // The rate and acceleration the inner loop uses are those of the value (trapezoidal differences).
    let (mut worst_rate, mut worst_acc) = (0.0_f64, 0.0_f64);
    for w in smooth.windows(2) {
        worst_rate = worst_rate.max((wrap_angle(w[1][0] - w[0][0]) / DT - 0.5 * (w[0][1] + w[1][1])).abs());
        worst_acc = worst_acc.max(((w[1][1] - w[0][1]) / DT - 0.5 * (w[0][2] + w[1][2])).abs());
    }
    println!("smooth: rate vs Δψ/h within {worst_rate:.2e} rad/s, acceleration vs Δψ̇/h within {worst_acc:.2e} rad/s²");
    assert!(
        worst_rate < 1e-3 && worst_acc < 0.01,
        "rate {worst_rate}, acc {worst_acc}"
    );
    // Starts at rest at the vehicle's yaw; is the tangent heading once the transition has decayed.
    assert_eq!(smooth[0], [0.0, 0.0, 0.0]);
    for k in 400..4030 {
        assert!(wrap_angle(smooth[k][0] - tangent[k][0]).abs() < 1e-3, "tick {k}");
    }
    for k in 1000..4030 {
        assert!(wrap_angle(smooth[k][0] - tangent[k][0]).abs() < 1e-9, "tick {k}");
    }
    // The hold starts at tick 4030 (‖v_xy‖ < 1e-5 m/s) while the heading still turns at 0.08 rad/s: the
    // reference runs on C² from there, overshoots the held 58.57° by a little and comes back to it.
    let held = tangent[HORIZON_TICKS - 1][0];
    let overshoot = smooth[4030..].iter().map(|x| x[0] - held).fold(0.0, f64::max);
    let last = smooth[HORIZON_TICKS - 1];
    println!(
        "final heading {:.3}°, overshoot {overshoot:.4} rad",
        last[0].to_degrees()
    );
    assert!(
        (last[0] - held).abs() < 1e-5,
        "final heading {}° vs held {}°",
        last[0].to_degrees(),
        held.to_degrees()
    );
    assert!(overshoot > 0.0 && overshoot < 0.03, "overshoot {overshoot} rad");
    assert!(
        last[1].abs() < 1e-3 && last[2].abs() < 1e-2,
        "final rate/acc {last:?}"
    );
}

#[test]
fn smooth_crosses_a_stop_and_reversal_mid_mission_without_a_step() {
    // Out along +x and back: v_xy passes through 0 at the turn and the tangent flips by π.
    let mission = Mission::from_json_str(
        r#"{"name": "out-and-back", "waypoints": [[0, 0, 0], [1, 0.2, -1], [0, 0, -1]],
            "times": [0, 2, 4], "horizon": 5}"#,
    )
    .unwrap();
    let tangent = mission_series(&mission, YawReference::TangentStep, 1000);
    let smooth = mission_series(&mission, YawReference::Smooth, 1000);
    let (flip, _) = largest_step(&tangent, 0);
    assert!(
        flip > 2.0,
        "expected the tangent to flip near π, largest step {flip}"
    );
    let (step, k) = largest_step(&smooth, 0);
    let (rate_step, kr) = largest_step(&smooth, 1);
    println!("out-and-back: tangent flip {flip:.3}, smooth step {step:.4} at {k}, rate step {rate_step:.3} at {kr}");
    // The π flip is absorbed like any jump: the triple pole turns the heading round at a peak rate of
    // 0.27·ω·π ≈ 8.5 rad/s, i.e. ≈ 0.043 rad per tick, with the rate changing by ≤ 0.23·ω²·π·h ≈ 0.36 rad/s.
    assert!(step < 0.045, "smooth step {step} rad at tick {k}");
    assert!(rate_step < 0.4, "smooth rate step {rate_step} rad/s at tick {kr}");
}

#[test]
fn smooth_filters_external_yaw_steps_the_short_way_round() {
    let external = |yaw: f64| {
        ReferenceInput::External(ExternalReference {
            yaw,
            ..ExternalReference::default()
        })
    };
    // Starts at the measured 3.0 rad, cmd.yaw = 3.1 then steps across ±π to −3.1 (0.083 rad the short way).
    let refs: Vec<_> = (0..600)
        .map(|k| external(if k < 300 { 3.1 } else { -3.1 }))
        .collect();
    let mut c = Controller::new(&gains(YawReference::Smooth), &Airframe::x8(), None).unwrap();
    let s = yaw_series(&mut c, &refs, 3.0);
    assert_eq!(s[0], [3.0, 0.0, 0.0]);
    let (step, k) = largest_step(&s, 0);
    assert!(step < 0.002, "largest change {step} rad at tick {k}");
    assert!((s[299][0] - 3.1).abs() < 1e-3, "settled at {}", s[299][0]);
    assert!(
        wrap_angle(s[599][0] + 3.1).abs() < 1e-3,
        "settled at {}",
        s[599][0]
    );
    // Short way: never passes through 0.
    assert!(s.iter().all(|x| x[0].abs() > PI - 0.2), "went the long way round");
    // tangent_step follows cmd.yaw as it is.
    let mut c = Controller::new(&gains(YawReference::TangentStep), &Airframe::x8(), None).unwrap();
    let s = yaw_series(&mut c, &refs, 3.0);
    assert_eq!(s[0][0], 3.1);
    assert_eq!(s[300][0], -3.1);
}
