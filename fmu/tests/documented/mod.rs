//! The documented variable names (fmu/README.md), written once for the tests that check the table against them:
//! table.rs (all names, for each airframe build) and interface.rs (types, causality, units per name).
use FunnelMRAC::airframe::MOTORS;

pub fn xyz(prefix: &str) -> Vec<String> {
    ["x", "y", "z"].iter().map(|a| format!("{prefix}.{a}")).collect()
}

pub fn motors(prefix: &str) -> Vec<String> {
    (1..=MOTORS).map(|m| format!("{prefix}[{m}]")).collect()
}

pub const FUNNEL_SCALARS: [&str; 10] = [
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
];

pub fn real_inputs() -> Vec<String> {
    let mut n = [
        xyz("pos"),
        xyz("vel"),
        xyz("omega"),
        xyz("cmd.pos"),
        xyz("cmd.vel"),
        xyz("cmd.acc"),
    ]
    .concat();
    n.extend(["quat.w", "quat.x", "quat.y", "quat.z", "cmd.yaw"].map(String::from));
    n
}

pub fn real_outputs() -> Vec<String> {
    let mut n = [
        motors("motor.thrust"),
        motors("motor.requested"),
        motors("motor.command"),
        xyz("u.moment"),
    ]
    .concat();
    n.extend([xyz("ref.pos"), xyz("ref.vel"), xyz("user.pos"), xyz("user.vel")].concat());
    n.extend(
        [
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
            "adapt.norm.Kx",
            "adapt.norm.Kr",
            "adapt.norm.Theta",
        ]
        .map(String::from),
    );
    n
}

/// The Integer output beside the Real ones.
pub const INTEGER_OUTPUT: &str = "funnel.case";

/// Every variable: the inputs, the outputs and the parameters.
// table.rs checks the whole list; interface.rs, which checks its parts name by name, does not call it.
#[allow(dead_code)]
pub fn documented_names() -> Vec<String> {
    let mut n = [real_inputs(), real_outputs()].concat();
    n.push(INTEGER_OUTPUT.into());
    n.extend(["controller", "reference", "gains_file", "mission_file"].map(String::from));
    n.extend(FUNNEL_SCALARS.map(String::from));
    n.extend(
        [
            "vehicle.mass",
            "funnel.warn_on_violation",
            "yaw_reference",
            "latency",
        ]
        .map(String::from),
    );
    n
}
