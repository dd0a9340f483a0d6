//! Latency compensation in the closed loop (beyond the paper): the rigid-body X8 with its tracking marker
//! (`support::delayed`) goes into the rate loop's limit cycle with one tick of measurement or actuator delay and is
//! lost within a second with two; with `latency` = the delay it flies as without delay. 5 s of the mission each
//! (the limit cycle is there from t ≈ 1 s); `cargo run --release --example latency_figures` gives the whole
//! mission's figures.
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use support::delayed::{fly, Delay, DelayedFlight, STEP};

const SECONDS: f64 = 5.0;
const LAWS: [ControllerKind; 2] = [ControllerKind::Funnel, ControllerKind::Classical];

fn controller(kind: ControllerKind, latency: f64) -> Controller {
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    Controller::new(&Gains::reference(kind), &Airframe::x8(), Some(&mission))
        .unwrap()
        .with_latency(latency)
        .unwrap()
}

fn measurement(ticks: usize) -> Delay {
    Delay {
        measurement_ticks: ticks,
        actuator: 0.0,
    }
}

fn actuator(seconds: f64) -> Delay {
    Delay {
        measurement_ticks: 0,
        actuator: seconds,
    }
}

/// Flies as the undelayed loop does: completed, ‖e‖ RMS within 5 %, no chatter, the funnel held.
fn assert_flies_as_undelayed(label: &str, f: &DelayedFlight, calm: &DelayedFlight) {
    assert!(f.completed(SECONDS), "{label}: lost at {} s", f.flown);
    assert!(
        f.rms_error <= 1.05 * calm.rms_error,
        "{label}: RMS ‖e‖ {} against {} without delay",
        f.rms_error,
        calm.rms_error
    );
    assert!(
        f.moment_chatter <= 1.5 * calm.moment_chatter,
        "{label}: moment chatter {} N·m/tick against {} without delay",
        f.moment_chatter,
        calm.moment_chatter
    );
    assert!(f.min_h > 0.0, "{label}: funnel violated, min H {}", f.min_h);
}

#[test]
fn one_tick_of_delay_sets_off_the_limit_cycle_and_compensation_removes_it() {
    for kind in LAWS {
        let calm = fly(&mut controller(kind, 0.0), Delay::NONE, SECONDS);
        for delay in [measurement(1), actuator(STEP)] {
            let label = format!("{kind:?}, {delay:?}");
            let raw = fly(&mut controller(kind, 0.0), delay, SECONDS);
            assert!(
                raw.moment_chatter > 50.0 * calm.moment_chatter && raw.rms_error > 2.0 * calm.rms_error,
                "{label}, uncompensated: chatter {} against {}, RMS ‖e‖ {} against {}: no limit cycle",
                raw.moment_chatter,
                calm.moment_chatter,
                raw.rms_error,
                calm.rms_error
            );
            let compensated = fly(&mut controller(kind, delay.total()), delay, SECONDS);
            assert_flies_as_undelayed(&format!("{label}, compensated"), &compensated, &calm);
        }
    }
}

#[test]
fn two_ticks_of_delay_lose_the_vehicle_and_compensation_flies_it() {
    for kind in LAWS {
        let calm = fly(&mut controller(kind, 0.0), Delay::NONE, SECONDS);
        for delay in [measurement(2), actuator(2.0 * STEP)] {
            let label = format!("{kind:?}, {delay:?}");
            let raw = fly(&mut controller(kind, 0.0), delay, SECONDS);
            assert!(raw.flown < 1.0, "{label}, uncompensated: flew {} s", raw.flown);
            let compensated = fly(&mut controller(kind, delay.total()), delay, SECONDS);
            assert_flies_as_undelayed(&format!("{label}, compensated"), &compensated, &calm);
        }
    }
}

/// 7.5 ms: the window holds one whole command and half of another.
#[test]
fn a_latency_between_ticks_is_compensated() {
    let delay = Delay {
        measurement_ticks: 1,
        actuator: 0.5 * STEP,
    };
    let kind = ControllerKind::Funnel;
    let calm = fly(&mut controller(kind, 0.0), Delay::NONE, SECONDS);
    let raw = fly(&mut controller(kind, 0.0), delay, SECONDS);
    assert!(raw.flown < SECONDS, "uncompensated: flew the {SECONDS} s");
    let compensated = fly(&mut controller(kind, delay.total()), delay, SECONDS);
    assert_flies_as_undelayed("7.5 ms, compensated", &compensated, &calm);
}
