//! The FMU per airframe: the interface has one motor variable per motor of the airframe it is built for, it ships
//! and flies that airframe, and it refuses an airframe resource of another motor count. Runs in every build
//! (`make test` also runs it with FUNNEL_MRAC_AIRFRAME=quad).
mod common;

use common::*;
use funnel_mrac::Airframe;
use FunnelMRAC::{airframe, vars};

#[test]
fn the_interface_has_one_motor_variable_per_motor() {
    let built = airframe::embedded().expect("the embedded airframe is valid");
    assert_eq!(built.name, airframe::NAME);
    assert_eq!(built.motor_count(), airframe::MOTORS);
    for group in ["motor.thrust", "motor.requested", "motor.command"] {
        let n = vars::variables()
            .iter()
            .filter(|v| v.name.starts_with(&format!("{group}[")))
            .count();
        assert_eq!(n, airframe::MOTORS, "{group}");
    }
    let shipped = std::fs::read_to_string(resources_dir().join(airframe::RESOURCE)).unwrap();
    assert_eq!(Airframe::from_json_str(&shipped).unwrap(), built);
}

#[test]
fn the_fmu_hovers_its_airframe() {
    let built = airframe::embedded().unwrap();
    let mut fmu = Fmu::new();
    let start = built.initial_marker_position;
    fmu.initialize(|f| {
        assert_eq!(f.set_integer("reference", 2), OK);
        assert_eq!(f.set_reals(&["pos.x", "pos.y", "pos.z"], &start), OK);
        let at_rest = [
            "vel.x", "vel.y", "vel.z", "omega.x", "omega.y", "omega.z", "quat.x", "quat.y", "quat.z",
        ];
        assert_eq!(f.set_reals(&at_rest, &[0.0; 9]), OK);
        assert_eq!(f.set_real("quat.w", 1.0), OK);
        assert_eq!(f.set_reals(&["cmd.pos.x", "cmd.pos.y", "cmd.pos.z"], &start), OK);
    });
    assert_eq!(fmu.do_step(0.005), OK);
    let share = built.mass * 9.80665 / built.motor_count() as f64;
    for i in 1..=airframe::MOTORS {
        let t = fmu.get_real(&format!("motor.thrust[{i}]"));
        assert!(
            (t - share).abs() < 0.05 * share,
            "motor {i}: {t} N, hover share {share} N"
        );
    }
}

#[test]
fn an_airframe_resource_of_another_motor_count_is_refused() {
    let other = if airframe::NAME == "quad" { "x8" } else { "quad" };
    let text = funnel_mrac::airframe::SHIPPED_AIRFRAMES
        .iter()
        .find(|(n, _)| *n == other)
        .unwrap()
        .1;
    let mut fmu = Fmu::new();
    std::fs::write(fmu.resources.join(airframe::RESOURCE), text).unwrap();
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.exit(), ERROR);
    let msg = fmu.last_error();
    assert!(
        msg.contains("airframe.json")
            && msg.contains(&format!(
                "built for `{}` with {}",
                airframe::NAME,
                airframe::MOTORS
            ))
            && msg.contains("make fmu AIRFRAME"),
        "{msg}"
    );
}
