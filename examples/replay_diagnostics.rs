//! Replays a `python -m sim` run's measurements through the controller core and prints every tick's
//! internal terms (μ_PD, μ_ad, safety scale, thrust and tilt references, moments, motor requests) as CSV, with
//! the run's own logged requests beside them to show that the replay is the run.
//!
//! Usage: `cargo run --release --example replay_diagnostics -- <run.csv> <funnel|classical|baseline>
//!         <smooth|tangent_step> [t_from] [t_to]`
//! (used by `python -m sim.analysis.dip`, which draws docs/figures/offnominal_funnel_dip.png).
use std::process::ExitCode;

use funnel_mrac::controller::{Measurement, ReferenceInput};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, YawReference, DEFAULT_MISSION};
use nalgebra::Vector3;

const STEP: f64 = 0.005;

fn parse<T: serde::de::DeserializeOwned>(what: &str, text: &str) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(text.to_string()))
        .map_err(|e| format!("{what}: `{text}` is not valid ({e})"))
}

fn run(args: &[String]) -> Result<(), String> {
    let [path, kind, yaw, rest @ ..] = args else {
        return Err("usage: replay_diagnostics <run.csv> <funnel|classical|baseline> <smooth|tangent_step> [t_from] [t_to]".into());
    };
    let bound = |i: usize, default: f64| -> Result<f64, String> {
        rest.get(i)
            .map_or(Ok(default), |s| s.parse().map_err(|e| format!("time `{s}`: {e}")))
    };
    let (t_from, t_to) = (bound(0, 0.0)?, bound(1, f64::INFINITY)?);
    let kind: ControllerKind = parse("controller", kind)?;
    let mut gains = Gains::reference(kind);
    gains.yaw_reference = parse::<YawReference>("yaw reference", yaw)?;
    let mission = Mission::from_json_str(DEFAULT_MISSION).map_err(|e| e.to_string())?;
    let mut controller =
        Controller::new(&gains, &Airframe::x8(), Some(&mission)).map_err(|e| e.to_string())?;

    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or(format!("`{path}` is empty"))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("`{path}` has no column `{name}`"))
    };
    let names = [
        "plant.pos.x",
        "plant.pos.y",
        "plant.pos.z",
        "plant.vel.x",
        "plant.vel.y",
        "plant.vel.z",
        "plant.quat.w",
        "plant.quat.x",
        "plant.quat.y",
        "plant.quat.z",
        "plant.omega.x",
        "plant.omega.y",
        "plant.omega.z",
    ];
    let idx: Vec<usize> = names.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
    let logged: Vec<usize> = (1..=8)
        .map(|i| col(&format!("motor.requested[{i}]")))
        .collect::<Result<_, _>>()?;
    let time = col("time")?;

    let mut out = String::from("time");
    for n in [
        "u1",
        "u2",
        "u3",
        "u4",
        "mu_pd.x",
        "mu_pd.y",
        "mu_pd.z",
        "mu_ad.x",
        "mu_ad.y",
        "mu_ad.z",
        "mu.x",
        "mu.y",
        "mu.z",
        "safety_scale",
        "roll_ref",
        "pitch_ref",
        "yaw_ref",
        "roll",
        "pitch",
        "yaw",
        "weight",
    ] {
        out += &format!(",{n}");
    }
    for i in 1..=8 {
        out += &format!(",requested[{i}],logged[{i}]");
    }
    println!("{out}");
    let weight = gains.vehicle.mass * gains.vehicle.gravity;
    for (row, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.parse::<f64>().unwrap_or(f64::NAN))
            .collect();
        let x = |i: usize| v[idx[i]];
        let m = Measurement {
            position: Vector3::new(x(0), x(1), x(2)),
            velocity: Vector3::new(x(3), x(4), x(5)),
            quaternion: [x(6), x(7), x(8), x(9)],
            omega: Vector3::new(x(10), x(11), x(12)),
        };
        let o = controller
            .step(&m, &ReferenceInput::Mission, STEP)
            .map_err(|e| format!("row {row} of `{path}`: {e}"))?;
        let t = v[time];
        if t < t_from || t > t_to {
            continue;
        }
        let d = &o.diagnostics;
        let mut out = format!("{t}");
        for x in [
            o.thrust,
            o.moment.x,
            o.moment.y,
            o.moment.z,
            d.mu_pd.x,
            d.mu_pd.y,
            d.mu_pd.z,
            d.mu_ad.x,
            d.mu_ad.y,
            d.mu_ad.z,
            d.mu.x,
            d.mu.y,
            d.mu.z,
            d.safety_scale,
            d.attitude_ref.x,
            d.attitude_ref.y,
            d.attitude_ref.z,
            d.attitude.x,
            d.attitude.y,
            d.attitude.z,
            weight,
        ] {
            out += &format!(",{x}");
        }
        for i in 0..8 {
            out += &format!(",{},{}", o.motor_requested[i], v[logged[i]]);
        }
        println!("{out}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("replay_diagnostics: {e}");
            ExitCode::from(2)
        }
    }
}
