//! A controller tick allocates nothing, for every shipped airframe (funnel with λ_sat's warm start and its fall-back, classical,
//! baseline), each without and with latency compensation: the FMU's doStep and a hardware loop can rely on it.

use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use support::RigidBody;

#[test]
fn controller_ticks_allocate_nothing() {
    for name in ["x8", "quad"] {
        for kind in [
            ControllerKind::Funnel,
            ControllerKind::Classical,
            ControllerKind::Baseline,
        ] {
            // Without latency compensation, and with 1.5 ticks of it (the prediction and its history).
            for latency in [0.0, 0.0075] {
                let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
                let airframe = Airframe::shipped(name).unwrap();
                let gains = Gains::shipped(name, kind).unwrap();
                let mut controller = Controller::new(&gains, &airframe, Some(&mission))
                    .unwrap()
                    .with_latency(latency)
                    .unwrap();
                let mut plant = RigidBody::new(&airframe);
                let mut thrust = funnel_mrac::MotorValues::zeros(airframe.motor_count());
                for k in 0..600 {
                    let m = plant.measurement();
                    let info = allocation_counter::measure(|| {
                        thrust = controller
                            .step(&m, &ReferenceInput::Mission, 0.005)
                            .unwrap()
                            .motor_thrust;
                    });
                    assert_eq!(
                        info.count_total, 0,
                        "{name} {kind:?} latency {latency}: tick {k} allocated"
                    );
                    plant.advance(&thrust, 0.005, 5);
                }
            }
        }
    }
    // The counter does see allocations on this thread.
    let seen = allocation_counter::measure(|| {
        std::hint::black_box(Box::new(1.0f64));
    });
    assert!(seen.count_total > 0);
}
