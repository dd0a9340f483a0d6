//! Mission loading, minimum-jerk generation (reference §10.2) and the yaw reference (§10.4, §15).
use std::path::{Path, PathBuf};

use funnel_mrac::trajectory::{Mission, Trajectory, TrajectorySample};
use nalgebra::Vector3;

const DT: f64 = 0.005; // controller tick, 200 Hz
const END: f64 = 20.16;
const HORIZON: f64 = 21.5;

fn lemniscate_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("config/missions/lemniscate.json")
}

fn lemniscate() -> (Mission, Trajectory) {
    let mission = Mission::from_file(&lemniscate_path()).expect("lemniscate mission loads");
    let traj = Trajectory::from_mission(&mission).expect("lemniscate trajectory generates");
    (mission, traj)
}

/// Run the yaw reference at 200 Hz from t = 0 to the horizon, stepping `held_yaw` like the controller.
fn run_200hz(traj: &Trajectory) -> Vec<(f64, TrajectorySample)> {
    let mut held = 0.0;
    let ticks = (HORIZON / DT).round() as usize;
    (0..=ticks)
        .map(|k| {
            let t = k as f64 * DT;
            (t, traj.sample(t, &mut held))
        })
        .collect()
}

#[test]
fn lemniscate_file_loads() {
    let (m, traj) = lemniscate();
    assert_eq!(m.name, "lemniscate");
    assert_eq!(m.waypoints.len(), 18);
    assert_eq!(m.times.len(), 18);
    assert_eq!(m.waypoints[1], [0.4, 0.2, -1.8]);
    assert_eq!(m.waypoints[17], [0.0, 0.0, -1.0]);
    // 1.2 x cumulative per-waypoint times [0, 1, …, 14, 14.6, 15.3, 16.8].
    let unit: Vec<f64> = (0..=14).map(f64::from).chain([14.6, 15.3, 16.8]).collect();
    for (k, (t, u)) in m.times.iter().zip(&unit).enumerate() {
        assert!((t - 1.2 * u).abs() < 1e-12, "times[{k}] = {t}");
    }
    assert_eq!(m.horizon, HORIZON);
    assert_eq!(traj.num_segments(), 17);
    assert_eq!(traj.end_time(), END);
    assert_eq!(traj.horizon(), HORIZON);
    // Round trip through JSON keeps the mission.
    let json = serde_json::to_string(&m).unwrap();
    assert_eq!(Mission::from_json_str(&json).unwrap(), m);
}

#[test]
fn passes_every_waypoint() {
    let (m, traj) = lemniscate();
    let wp = |k: usize| Vector3::from(m.waypoints[k]);
    for s in 0..traj.num_segments() {
        let start = traj.segment_derivatives(s, 0.0, 0);
        let end = traj.segment_derivatives(s, traj.segment_duration(s), 0);
        assert!((start - wp(s)).amax() < 1e-9, "segment {s} start {start:?}");
        assert!((end - wp(s + 1)).amax() < 1e-9, "segment {s} end {end:?}");
    }
    let mut held = 0.0;
    for (k, &t) in m.times.iter().enumerate() {
        let p = traj.sample(t, &mut held).pos;
        assert!((p - wp(k)).amax() < 1e-9, "sample at t_{k} = {t}: {p:?}");
    }
}

#[test]
fn c3_continuous_with_free_snap_at_interior_waypoints() {
    let (_, traj) = lemniscate();
    let mut max_snap_jump: f64 = 0.0;
    for s in 0..traj.num_segments() - 1 {
        let ts = traj.segment_duration(s);
        for order in 1..=3 {
            let left = traj.segment_derivatives(s, ts, order);
            let right = traj.segment_derivatives(s + 1, 0.0, order);
            assert!(
                (left - right).amax() < 1e-8,
                "derivative {order} jumps at waypoint {}: {left:?} vs {right:?}",
                s + 1
            );
        }
        let jump = traj.segment_derivatives(s, ts, 4) - traj.segment_derivatives(s + 1, 0.0, 4);
        max_snap_jump = max_snap_jump.max(jump.amax());
    }
    // C3, not C4: snap jumps (reference: up to ≈156 m/s⁴).
    assert!(
        (max_snap_jump - 156.0).abs() < 1.0,
        "max snap jump {max_snap_jump}"
    );
}

#[test]
fn rest_at_both_ends() {
    let (_, traj) = lemniscate();
    let last = traj.num_segments() - 1;
    let tl = traj.segment_duration(last);
    for order in 1..=3 {
        let a = traj.segment_derivatives(0, 0.0, order);
        let b = traj.segment_derivatives(last, tl, order);
        assert!(a.amax() < 1e-9, "derivative {order} at start: {a:?}");
        assert!(b.amax() < 1e-9, "derivative {order} at end: {b:?}");
    }
}

#[test]
fn peak_speed_and_acceleration_match_reference() {
    let (_, traj) = lemniscate();
    let (v, a) = traj.peak_speed_and_acceleration(1e-3);
    assert!((v - 2.588).abs() < 0.002, "peak speed {v}");
    assert!((a - 5.456).abs() < 0.005, "peak acceleration {a}");
}

#[test]
fn holds_start_and_hovers_after_end_until_horizon() {
    let (_, traj) = lemniscate();
    let mut held = 0.3;
    let before = traj.sample(-0.5, &mut held);
    assert_eq!(before.pos, Vector3::zeros());
    assert_eq!(before.vel, Vector3::zeros());
    assert_eq!(held, 0.3);
    let hover = Vector3::new(0.0, 0.0, -1.0);
    for t in [END, 20.5, 21.0, HORIZON - DT, HORIZON, 30.0] {
        let s = traj.sample(t, &mut held);
        assert!((s.pos - hover).amax() < 1e-9, "t = {t}: {:?}", s.pos);
        assert_eq!(s.vel, Vector3::zeros(), "t = {t}");
        assert_eq!(s.acc, Vector3::zeros(), "t = {t}");
        assert_eq!(s.jerk, Vector3::zeros(), "t = {t}");
        assert_eq!((s.yaw, s.yaw_rate, s.yaw_acc), (0.3, 0.0, 0.0), "t = {t}");
    }
    // Just before the end the polynomial is already at rest at the hover point.
    let s = traj.sample(END - 1e-6, &mut 0.0);
    assert!((s.pos - hover).amax() < 1e-9 && s.vel.amax() < 1e-9);
}

#[test]
fn yaw_reference_at_200hz() {
    let (_, traj) = lemniscate();
    let run = run_200hz(&traj);
    assert_eq!(run.len(), 4301);

    // Held at 0 while ‖v_xy‖ < 1e-5 m/s: ticks 0–2; tick 3 (t = 0.015 s) steps to ≈ −6.34°.
    let first = run.iter().position(|(_, s)| s.vel.xy().norm() >= 1e-5).unwrap();
    assert_eq!(first, 3);
    for (t, s) in &run[..first] {
        assert_eq!((s.yaw, s.yaw_rate, s.yaw_acc), (0.0, 0.0, 0.0), "t = {t}");
    }
    let step = run[first].1.yaw.to_degrees();
    assert!((step + 6.34).abs() < 0.02, "initial yaw step {step}°");

    // ‖v_xy‖ never returns near zero before the end: the yaw follows the tangent on every tick
    // from tick 3 until ‖v_xy‖ decays below 1e-5 m/s in the last 15 ms (tick 4030, t = 20.15 s).
    let last_moving = run
        .iter()
        .rposition(|(t, s)| *t < END && s.vel.xy().norm() >= 1e-5)
        .unwrap();
    assert_eq!(last_moving, 4029);
    for (t, s) in &run[first..=last_moving] {
        assert_eq!(s.yaw, s.vel.y.atan2(s.vel.x), "t = {t}");
    }
    let min_vxy = run
        .iter()
        .filter(|(t, _)| *t >= 0.5 && *t <= END - 0.5)
        .map(|(_, s)| s.vel.xy().norm())
        .fold(f64::INFINITY, f64::min);
    assert!(min_vxy > 0.2, "min ‖v_xy‖ on [0.5, 19.66] s: {min_vxy}");

    // Peak |ψ̇| ≈ 2.50 rad/s near 2.57 s.
    let (t_peak, peak) = run
        .iter()
        .map(|(t, s)| (*t, s.yaw_rate.abs()))
        .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    assert!((peak - 2.50).abs() < 0.01, "peak yaw rate {peak} rad/s");
    assert!((t_peak - 2.57).abs() < 0.011, "peak yaw rate at {t_peak} s");

    // Final held heading ≈ 58.57°, held with zero rate from the end to the horizon.
    let final_yaw = run.last().unwrap().1.yaw.to_degrees();
    assert!((final_yaw - 58.57).abs() < 0.02, "final heading {final_yaw}°");
    for (t, s) in &run[last_moving + 1..] {
        assert_eq!(s.yaw.to_degrees(), final_yaw, "t = {t}");
        assert_eq!((s.yaw_rate, s.yaw_acc), (0.0, 0.0), "t = {t}");
    }
}

#[test]
fn yaw_rate_and_acceleration_match_finite_differences() {
    let (_, traj) = lemniscate();
    let h = 1e-5;
    let yaw = |t: f64| traj.sample(t, &mut 0.0).yaw;
    let rate = |t: f64| traj.sample(t, &mut 0.0).yaw_rate;
    let wrap = |a: f64| (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    for k in 1..200 {
        let t = 0.05 + k as f64 * 0.1; // between waypoints (snap jumps there)
        let s = traj.sample(t, &mut 0.0);
        let d_yaw = wrap(yaw(t + h) - yaw(t - h)) / (2.0 * h);
        let d_rate = (rate(t + h) - rate(t - h)) / (2.0 * h);
        assert!(
            (d_yaw - s.yaw_rate).abs() < 1e-5 * (1.0 + s.yaw_rate.abs()),
            "t = {t}: ψ̇ {} vs {d_yaw}",
            s.yaw_rate
        );
        assert!(
            (d_rate - s.yaw_acc).abs() < 1e-4 * (1.0 + s.yaw_acc.abs()),
            "t = {t}: ψ̈ {} vs {d_rate}",
            s.yaw_acc
        );
        // Translational derivatives agree with finite differences too.
        let p = |t: f64| traj.sample(t, &mut 0.0);
        let dv = (p(t + h).pos - p(t - h).pos) / (2.0 * h);
        let dj = (p(t + h).acc - p(t - h).acc) / (2.0 * h);
        assert!(
            (dv - s.vel).amax() < 1e-6 && (dj - s.jerk).amax() < 1e-4,
            "t = {t}"
        );
    }
}

#[test]
fn sample_does_not_allocate() {
    let (_, traj) = lemniscate();
    let mut held = 0.0;
    let mut acc = 0.0;
    // allocation-counter counts this thread's allocations only, so parallel tests do not interfere.
    let info = allocation_counter::measure(|| {
        for k in 0..=4300 {
            acc += traj.sample(k as f64 * DT, &mut held).pos.z;
        }
    });
    assert!(acc.is_finite());
    assert_eq!(info.count_total, 0, "sample allocated");
    // The counter does see allocations on this thread.
    let seen = allocation_counter::measure(|| {
        std::hint::black_box(Box::new(1.0f64));
    });
    assert!(seen.count_total > 0);
}

#[test]
fn two_waypoints_give_the_rest_to_rest_septic() {
    // With 2 waypoints the 8 constraints fix the polynomial: 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷.
    // Long duration and a late start also exercise the conditioning of the KKT solve.
    let mission = Mission {
        name: "line".into(),
        description: None,
        waypoints: vec![[0.0, 0.0, 0.0], [3.0, -2.0, -1.5]],
        times: vec![5.0, 65.0],
        horizon: 70.0,
    };
    let traj = Trajectory::from_mission(&mission).unwrap();
    let mut held = 0.0;
    for k in 0..=60 {
        let s = k as f64 / 60.0;
        let shape = s.powi(4) * (35.0 - 84.0 * s + 70.0 * s * s - 20.0 * s.powi(3));
        let p = traj.sample(5.0 + 60.0 * s, &mut held).pos;
        let expect = Vector3::new(3.0, -2.0, -1.5) * shape;
        assert!((p - expect).amax() < 1e-9, "s = {s}: {p:?} vs {expect:?}");
    }
    // The heading held at the end is the path tangent (the velocity is tiny there, so allow rounding).
    assert!((held - (-2.0f64).atan2(3.0)).abs() < 1e-6, "held {held}");
}

#[test]
fn long_uneven_missions_generate_accurately() {
    let (m, _) = lemniscate();
    // Times stretched 5x with very uneven segments.
    let mut mission = m.clone();
    let mut t = 0.0;
    for (k, tk) in mission.times.iter_mut().enumerate() {
        *tk = t;
        t += if k % 3 == 0 { 0.3 } else { 9.0 };
    }
    mission.horizon = t + 10.0;
    let traj = Trajectory::from_mission(&mission).unwrap();
    for (k, &tk) in mission.times.iter().enumerate() {
        let p = traj.sample(tk, &mut 0.0).pos;
        assert!((p - Vector3::from(mission.waypoints[k])).amax() < 1e-9);
    }
}

fn err_of(json: &str) -> funnel_mrac::error::ConfigError {
    Mission::from_json_str(json).expect_err("mission must be rejected")
}

const GOOD: &str =
    r#"{"name": "m", "waypoints": [[0,0,0],[1,0,-1],[2,1,-1]], "times": [0, 1, 2], "horizon": 3}"#;

#[test]
fn good_minimal_mission_is_accepted() {
    let m = Mission::from_json_str(GOOD).unwrap();
    assert_eq!(m.description, None);
    assert!(Trajectory::from_mission(&m).is_ok());
}

#[test]
fn bad_missions_name_the_field() {
    let e = err_of(&GOOD.replace("[0, 1, 2]", "[0, 1, 1]"));
    assert_eq!(e.field, "times[2]");
    assert!(e.rule.contains("strictly increasing"), "{e}");

    let e = err_of(&GOOD.replace("[0, 1, 2]", "[0, 2, 1]"));
    assert_eq!(e.field, "times[2]");

    let e = err_of(&GOOD.replace("[0, 1, 2]", "[0, 1]"));
    assert_eq!(e.field, "times");
    assert!(e.rule.contains('3') && e.rule.contains('2'), "{e}");

    let e = err_of(
        &GOOD
            .replace("[[0,0,0],[1,0,-1],[2,1,-1]]", "[[0,0,0]]")
            .replace("[0, 1, 2]", "[0]"),
    );
    assert_eq!(e.field, "waypoints");

    let e = err_of(&GOOD.replace("[0, 1, 2]", "[-0.5, 1, 2]"));
    assert_eq!(e.field, "times[0]");

    let e = err_of(&GOOD.replace("\"horizon\": 3", "\"horizon\": 1.5"));
    assert_eq!(e.field, "horizon");

    let e = err_of(&GOOD.replace("\"horizon\": 3", "\"horizon\": 3, \"hover_time\": 2"));
    assert_eq!(e.field, "mission");
    assert!(e.rule.contains("hover_time") && e.rule.contains("line 1"), "{e}");

    let e = err_of(&GOOD.replace("\"name\": \"m\", ", ""));
    assert_eq!(e.field, "mission");
    assert!(e.rule.contains("name"), "{e}");

    let e = err_of("{\n  \"name\": \"m\",\n  \"waypoints\": [[0,0,0],\n}");
    assert_eq!(e.field, "mission");
    assert!(e.rule.contains("line 4"), "{e}");

    // JSON has no NaN literal: serde rejects it.
    let e = err_of(&GOOD.replace("[1,0,-1]", "[1,NaN,-1]"));
    assert_eq!(e.field, "mission");
}

#[test]
fn non_finite_values_name_their_path() {
    let mut m = Mission::from_json_str(GOOD).unwrap();
    m.waypoints[1][1] = f64::NAN;
    assert_eq!(m.validate().unwrap_err().field, "waypoints[1][1]");
    assert_eq!(Trajectory::from_mission(&m).unwrap_err().field, "waypoints[1][1]");

    let mut m = Mission::from_json_str(GOOD).unwrap();
    m.times[2] = f64::INFINITY;
    assert_eq!(m.validate().unwrap_err().field, "times[2]");

    let mut m = Mission::from_json_str(GOOD).unwrap();
    m.horizon = f64::NAN;
    assert_eq!(m.validate().unwrap_err().field, "horizon");
}

#[test]
fn file_errors_name_the_path() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/missions/does-not-exist.json");
    let e = Mission::from_file(&path).unwrap_err();
    assert_eq!(e.field, "mission");
    assert!(e.rule.contains("does-not-exist.json"), "{e}");
}
