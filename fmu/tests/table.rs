//! The variable table as the interface: a GUID of UUID shape, the documented variable names, one input slot
//! per Real input (moved from generated_files.rs, now in fmu/tools, which checks the files rendered from it).
use FunnelMRAC::values::N_INPUTS;
use FunnelMRAC::vars::{self, Role};

#[test]
fn guid_is_a_braced_uuid_shape_and_depends_on_the_table() {
    let guid = vars::guid();
    let groups: Vec<_> = guid.trim_matches(|c| c == '{' || c == '}').split('-').collect();
    assert_eq!(
        groups.iter().map(|g| g.len()).collect::<Vec<_>>(),
        [8, 4, 4, 4, 12],
        "{guid}"
    );
    assert!(guid.starts_with('{') && guid.ends_with('}'));
}

#[test]
fn interface_names_are_the_documented_ones() {
    let mut expected: Vec<String> = Vec::new();
    for group in ["pos", "vel", "omega"] {
        expected.extend(["x", "y", "z"].map(|a| format!("{group}.{a}")));
    }
    expected.extend(["w", "x", "y", "z"].map(|a| format!("quat.{a}")));
    for group in ["cmd.pos", "cmd.vel", "cmd.acc"] {
        expected.extend(["x", "y", "z"].map(|a| format!("{group}.{a}")));
    }
    for group in ["motor.thrust", "motor.requested", "motor.command"] {
        expected.extend((1..=FunnelMRAC::airframe::MOTORS).map(|i| format!("{group}[{i}]")));
    }
    for group in ["u.moment", "ref.pos", "ref.vel", "user.pos", "user.vel"] {
        expected.extend(["x", "y", "z"].map(|a| format!("{group}.{a}")));
    }
    expected.extend(
        [
            "cmd.yaw",
            "u.thrust",
            "user.yaw",
            "error.norm",
            "error.user_norm",
            "funnel.weighted_error",
            "funnel.diameter",
            "funnel.eta",
            "funnel.H",
            "funnel.xi",
            "funnel.lambda_sat",
            "funnel.case",
            "adapt.norm.Kx",
            "adapt.norm.Kr",
            "adapt.norm.Theta",
            "controller",
            "reference",
            "gains_file",
            "mission_file",
            "funnel.eta_max",
            "funnel.delta1",
            "funnel.delta2",
            "funnel.delta3",
            "funnel.diameter0",
            "funnel.e_min",
            "funnel.u_max",
            "funnel.u_min",
            "funnel.du_min",
            "funnel.nu",
            "vehicle.mass",
            "funnel.warn_on_violation",
            "yaw_reference",
        ]
        .map(String::from),
    );
    let mut actual: Vec<String> = vars::variables().iter().map(|v| v.name.clone()).collect();
    expected.sort();
    actual.sort();
    assert_eq!(actual, expected);
}

#[test]
fn every_input_has_its_own_slot() {
    let mut slots: Vec<usize> = vars::variables()
        .iter()
        .filter_map(|v| match v.role {
            Role::Input(i) => Some(i as usize),
            _ => None,
        })
        .collect();
    slots.sort();
    assert_eq!(slots, (0..N_INPUTS).collect::<Vec<_>>());
}
