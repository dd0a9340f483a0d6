//! A controller tick allocates nothing (funnel with λ_sat's warm start and its fall-back, classical,
//! baseline): the FMU's doStep and a hardware loop can rely on it.

use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use support::RigidBody;

#[test]
fn controller_ticks_allocate_nothing() {
    for kind in [
        ControllerKind::Funnel,
        ControllerKind::Classical,
        ControllerKind::Baseline,
    ] {
        let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
        let mut controller =
            Controller::new(&Gains::reference(kind), &Airframe::x8(), Some(&mission)).unwrap();
        let mut plant = RigidBody::x8(2.025);
        let mut thrust = funnel_mrac::MotorValues::zeros(8);
        for k in 0..600 {
            let m = plant.measurement();
            let info = allocation_counter::measure(|| {
                thrust = controller
                    .step(&m, &ReferenceInput::Mission, 0.005)
                    .unwrap()
                    .motor_thrust;
            });
            assert_eq!(info.count_total, 0, "{kind:?}: tick {k} allocated");
            plant.advance(&thrust, 0.005, 5);
        }
    }
    // The counter does see allocations on this thread.
    let seen = allocation_counter::measure(|| {
        std::hint::black_box(Box::new(1.0f64));
    });
    assert!(seen.count_total > 0);
}
