//! The figures of latency compensation on the rigid-body X8 with its tracking marker (docs/controller.md, "Beyond the paper:
//! latency compensation"): every law through measurement and actuator delays, without and with `latency` = the
//! delay, the mission-time lead for an actuator-side delay, the mixer's yaw coefficient in the prediction, and how
//! long a measurement delay the compensation carries (the bound `latency::MAX_LATENCY`).
//!
//! Usage: `cargo run --release --example latency_figures [seconds]` (default 21.5, the whole mission).
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use support::delayed::{fly, Delay, DelayedFlight, STEP};

fn controller(kind: ControllerKind, airframe: &Airframe, latency: f64, lead: f64) -> Controller {
    let mission = Mission::from_json_str(DEFAULT_MISSION).expect("the shipped mission parses");
    let mut controller = Controller::new(&Gains::reference(kind), airframe, Some(&mission))
        .and_then(|c| c.with_latency(latency))
        .expect("the reference gains and a latency in range are valid");
    if lead > 0.0 {
        // The mission sampled `lead` ahead: the controller clock starts there.
        let mut state = controller.state().clone();
        state.time = lead;
        controller
            .restore_state(state)
            .expect("a later start time is a valid state");
    }
    controller
}

fn row(label: &str, seconds: f64, f: &DelayedFlight) {
    let outcome = if f.completed(seconds) {
        "completed".to_string()
    } else {
        format!("lost at {:.2} s", f.flown)
    };
    let min_h = if f.min_h < 1.0 {
        format!("{:.3}", f.min_h)
    } else {
        "—".to_string()
    };
    println!(
        "| {label} | {outcome} | {:.4} | {:.3} | {min_h} | {:.4} | {:.4} |",
        f.rms_error, f.max_error, f.rms_mission_error, f.moment_chatter
    );
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(21.5, |s| s.parse().expect("seconds: a number"));
    let x8 = Airframe::x8();
    // The mixer's view of the vehicle: its arms and c_t instead of the physical positions and K_τ/K_ω.
    let mut mixer_view = x8.clone();
    for m in &mut mixer_view.motors {
        m.position = m.mixer_position;
    }
    mixer_view.reaction_torque_coefficient = mixer_view.yaw_torque_coefficient;
    let tick = |n: usize| Delay {
        measurement_ticks: n,
        actuator: 0.0,
    };
    let actuator = |s: f64| Delay {
        measurement_ticks: 0,
        actuator: s,
    };
    let delays = [
        tick(1),
        tick(2),
        actuator(STEP),
        actuator(2.0 * STEP),
        Delay {
            measurement_ticks: 1,
            actuator: 0.5 * STEP,
        },
    ];
    println!("{seconds} s of the lemniscate, rigid-body X8 with its tracking marker, 0.5-ms actuator grid\n");
    println!(
        "| run | outcome | RMS ‖e‖ | max ‖e‖ | min H | RMS ‖p − p_mission(t)‖ | moment chatter (N·m/tick) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for kind in [
        ControllerKind::Funnel,
        ControllerKind::Classical,
        ControllerKind::Baseline,
    ] {
        let name = kind.name();
        let f = fly(&mut controller(kind, &x8, 0.0, 0.0), Delay::NONE, seconds);
        row(&format!("{name}, no delay"), seconds, &f);
        for d in delays {
            let what = format!(
                "{name}, {} ms meas. + {} ms act.",
                d.measurement_ticks as f64 * 5.0,
                d.actuator * 1e3
            );
            let f = fly(&mut controller(kind, &x8, 0.0, 0.0), d, seconds);
            row(&format!("{what}, latency 0"), seconds, &f);
            let f = fly(&mut controller(kind, &x8, d.total(), 0.0), d, seconds);
            row(&format!("{what}, latency {} ms", d.total() * 1e3), seconds, &f);
            if d.actuator > 0.0 {
                let f = fly(&mut controller(kind, &x8, d.total(), d.actuator), d, seconds);
                row(
                    &format!(
                        "{what}, latency {} ms, mission {} ms ahead",
                        d.total() * 1e3,
                        d.actuator * 1e3
                    ),
                    seconds,
                    &f,
                );
            }
            if d.total() >= 2.0 * STEP {
                let f = fly(&mut controller(kind, &mixer_view, d.total(), 0.0), d, seconds);
                row(
                    &format!("{what}, latency {} ms, mixer's c_t and arms", d.total() * 1e3),
                    seconds,
                    &f,
                );
            }
        }
    }
    println!("\nMeasurement delay of n ticks, latency = the delay\n");
    println!(
        "| run | outcome | RMS ‖e‖ | max ‖e‖ | min H | RMS ‖p − p_mission(t)‖ | moment chatter (N·m/tick) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for kind in [ControllerKind::Funnel, ControllerKind::Classical] {
        for n in [3, 4, 6, 8, 10] {
            let d = tick(n);
            let f = fly(&mut controller(kind, &x8, d.total(), 0.0), d, seconds);
            row(
                &format!("{}, {} ms meas., latency {} ms", kind.name(), n * 5, n * 5),
                seconds,
                &f,
            );
        }
    }
}
