//! Airframe files: the shipped ones load with the reference's numbers; bad ones are refused at load, with the
//! field's JSON path and the rule, before any controller or plant is built.
use funnel_mrac::airframe::SHIPPED_AIRFRAMES;
use funnel_mrac::{Airframe, ConfigError, Controller, ControllerKind, Gains};
use serde_json::{json, Value};

fn shipped_json(name: &str) -> Value {
    let (_, text) = SHIPPED_AIRFRAMES.iter().find(|(n, _)| *n == name).unwrap();
    serde_json::from_str(text).unwrap()
}

fn refused(what: &str, edit: impl FnOnce(&mut Value), field: &str, rule_fragment: &str) -> ConfigError {
    let mut value = shipped_json("quad");
    edit(&mut value);
    let err = match Airframe::from_json_str(&value.to_string()) {
        Ok(_) => panic!("{what}: accepted, expected an error on `{field}`"),
        Err(e) => e,
    };
    assert_eq!(err.field, field, "{what}: {err}");
    assert!(
        err.rule.contains(rule_fragment),
        "{what}: `{}` lacks `{rule_fragment}`",
        err.rule
    );
    assert!(
        err.to_string().contains(field),
        "{what}: the message names the field: {err}"
    );
    err
}

#[test]
fn the_shipped_airframes_load() {
    let x8 = Airframe::x8();
    assert_eq!(x8.motor_count(), 8);
    // The mixer numbers the gains files carried before (arm_x, arm_y, yaw_coefficient, thrust limits).
    for m in &x8.motors {
        assert_eq!(m.mixer_position.map(f64::abs), [0.0881269, 0.108345]);
        assert_eq!((m.thrust_min, m.thrust_max), (0.6275, 10.625));
    }
    assert_eq!(x8.yaw_torque_coefficient, 0.01);
    let quad = Airframe::shipped("quad").unwrap();
    assert_eq!(quad.motor_count(), 4);
    assert_eq!(
        quad.motors.iter().map(|m| m.spin).collect::<Vec<_>>(),
        [1, -1, 1, -1]
    );
    assert!(Airframe::shipped("hexa").unwrap_err().rule.contains("x8"));
}

/// QUAD_config.yaml's SolidWorks inertia (x-front, y-up, z-right) rotated into FRD the way X8_config.yaml's is
/// (I_xy = Lxz, I_xz = −Lxy, I_yz = −Lyz, I_yy = Lzz, I_zz = Lyy); the X8's check is the same rotation.
#[test]
fn the_inertias_are_the_reference_solidworks_values_in_frd() {
    let frd = |l: [f64; 6]| {
        let [xx, yy, zz, xy, xz, yz] = l;
        [[xx, xz, -xy], [xz, zz, -yz], [-xy, -yz, yy]]
    };
    let cases = [
        (
            "x8",
            [
                0.0227199027,
                0.0161469360,
                0.0220204718,
                0.0010034978,
                -0.0000065570,
                -0.0000056584,
            ],
        ),
        (
            "quad",
            [
                3761823.15e-9,
                6391674.43e-9,
                4241605.83e-9,
                -10891.84e-9,
                4088.23e-9,
                -854.35e-9,
            ],
        ),
    ];
    for (name, l) in cases {
        let expected = frd(l);
        let actual = Airframe::shipped(name).unwrap().inertia;
        // The X8 file keeps the reference document's rounding to 7 decimals (§2.1).
        let tol = 5e-8;
        for i in 0..3 {
            for j in 0..3 {
                assert!((actual[i][j] - expected[i][j]).abs() <= tol, "{name} I[{i}][{j}]");
            }
        }
    }
}

#[test]
fn bad_motor_counts_and_spins_are_refused() {
    refused(
        "3 motors",
        |v| drop(v["motors"].as_array_mut().unwrap().pop()),
        "motors",
        "4 to 12",
    );
    refused(
        "13 motors",
        |v| {
            let m = v["motors"][0].clone();
            v["motors"] = Value::Array(vec![m; 13]);
        },
        "motors",
        "got 13",
    );
    refused(
        "spin 0",
        |v| v["motors"][1]["spin"] = json!(0),
        "motors[1].spin",
        "+1",
    );
    refused(
        "spin 2",
        |v| v["motors"][3]["spin"] = json!(2),
        "motors[3].spin",
        "-1",
    );
    refused(
        "spin 1.5",
        |v| v["motors"][3]["spin"] = json!(1.5),
        "motors[3].spin",
        "whole number",
    );
}

#[test]
fn non_finite_and_out_of_range_numbers_are_refused() {
    // JSON has no NaN; a number beyond f64 is the file's way to be non-finite.
    let mut v = shipped_json("quad");
    v["mass"] = json!(1.0);
    let text = v.to_string().replace("\"mass\":1.0", "\"mass\":1e999");
    let err = Airframe::from_json_str(&text).unwrap_err();
    assert!(err.to_string().contains("line 1"), "{err}");
    let mut airframe = Airframe::x8();
    airframe.motors[5].mixer_position[0] = f64::NAN;
    let err = airframe.validate().unwrap_err();
    assert_eq!(err.field, "motors[5].mixer_position[0]");
    assert!(err.rule.contains("finite"));
    refused("mass 0", |v| v["mass"] = json!(0.0), "mass", "> 0");
    refused(
        "asymmetric inertia",
        |v| v["inertia"][0][1] = json!(1e-3),
        "inertia",
        "symmetric",
    );
    // Positive definite, but no rigid body has J_zz above J_xx + J_yy.
    refused(
        "inertia breaking the triangle inequality",
        |v| v["inertia"] = json!([[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 5e-3]]),
        "inertia",
        "triangle inequality of principal moments",
    );
    // A flat plate is on the boundary, and its rounding must not refuse it.
    let mut plate = shipped_json("quad");
    plate["inertia"] = json!([[0.003, 0.0, 0.0], [0.0, 0.004, 0.0], [0.0, 0.0, 0.007]]);
    Airframe::from_json_str(&plate.to_string()).unwrap();
    refused(
        "efficiency 1.5",
        |v| v["motors"][0]["efficiency"] = json!(1.5),
        "motors[0].efficiency",
        "[0, 1]",
    );
}

#[test]
fn thrust_max_below_thrust_min_is_refused() {
    refused(
        "thrust_max < thrust_min",
        |v| v["motors"][2]["thrust_max"] = json!(0.5),
        "motors[2].thrust_max",
        "thrust_min",
    );
}

#[test]
fn layouts_that_cannot_produce_a_moment_are_refused() {
    refused(
        "all motors spin the same way",
        |v| {
            for m in v["motors"].as_array_mut().unwrap() {
                m["spin"] = json!(1);
            }
        },
        "motors",
        "independent yaw moment",
    );
    refused(
        "all motors on the x axis",
        |v| {
            for m in v["motors"].as_array_mut().unwrap() {
                m["mixer_position"][1] = json!(0.0);
            }
        },
        "motors",
        "independent roll moment",
    );
    // The plant's layout is held to the same rule: a file whose mixer is fine but whose motors sit on a line
    // could not be flown by the plant.
    let err = refused(
        "physical positions all on the x axis",
        |v| {
            for m in v["motors"].as_array_mut().unwrap() {
                m["position"][1] = json!(0.0);
            }
        },
        "motors",
        "independent roll moment",
    );
    assert!(
        err.rule.contains("the plant's layout") && err.rule.contains("motors[].position[1]"),
        "{err}"
    );
    // Four motors on one diagonal line: roll and pitch are the same moment.
    refused(
        "motors on a line",
        |v| {
            for (i, m) in v["motors"].as_array_mut().unwrap().iter_mut().enumerate() {
                let a = if i % 2 == 0 { 0.1 } else { -0.1 };
                m["mixer_position"] = json!([a, a]);
            }
        },
        "motors",
        "moment",
    );
}

#[test]
fn a_name_that_is_not_a_word_is_refused() {
    // It names the FMU (FunnelMRAC-<name>.fmu) and the results directory.
    for name in ["", "my quad", "../quad"] {
        refused(
            name,
            |v| v["name"] = json!(name),
            "name",
            "a word of letters, digits, - or _",
        );
    }
}

#[test]
fn missing_and_unknown_fields_are_named() {
    refused(
        "no drag",
        |v| drop(v.as_object_mut().unwrap().remove("drag_coefficient")),
        "drag_coefficient",
        "missing",
    );
    refused(
        "a motor without spin",
        |v| drop(v["motors"][1].as_object_mut().unwrap().remove("spin")),
        "motors[1].spin",
        "missing",
    );
    refused(
        "a typo",
        |v| v["motors"][0]["thrust_mx"] = json!(3.0),
        "motors[0].thrust_mx",
        "unknown field",
    );
}

#[test]
fn a_gains_file_with_the_former_mixer_section_says_where_it_went() {
    let mut v: Value = serde_json::from_str(funnel_mrac::config::DEFAULT_FUNNEL_GAINS).unwrap();
    v["mixer"] = json!({"arm_x": 0.0881269, "arm_y": 0.108345, "yaw_coefficient": 0.01,
                        "thrust_min": 0.6275, "thrust_max": 10.625});
    let err = Gains::from_json_str(&v.to_string()).unwrap_err();
    assert_eq!(err.field, "mixer");
    assert!(err.rule.contains("airframe file"), "{err}");
}

#[test]
fn the_shipped_gains_build_a_controller_for_their_airframe() {
    for name in ["x8", "quad"] {
        let airframe = Airframe::shipped(name).unwrap();
        for kind in [
            ControllerKind::Funnel,
            ControllerKind::Classical,
            ControllerKind::Baseline,
        ] {
            let gains = Gains::shipped(name, kind).unwrap();
            assert_eq!(
                gains.vehicle.mass, airframe.mass,
                "{name}: m̂ is the airframe's estimate"
            );
            let c = Controller::new(&gains, &airframe, None).unwrap();
            assert_eq!(c.mixer().motor_count(), airframe.motor_count());
        }
    }
    // The GA file verbatim (see config/gains/quad/README.md) is a valid gains file too.
    let ga = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/gains/quad/funnel-ga.json"
    ));
    Gains::from_json_str(&ga.unwrap()).unwrap();
}
