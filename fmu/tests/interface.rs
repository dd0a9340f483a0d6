//! The interface of issue 3 as the modelDescription declares it: names, types, causality, variability,
//! start values and units (moved from tests/python/test_fmu_interface.py; the XML rendering of these rows
//! is checked by fmu/tools/tests/generated_files.rs and by fmpy validate / fmutool in
//! tests/python/test_fmu_validation.py).
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

mod documented;

use documented::{motors, real_inputs, real_outputs, xyz, FUNNEL_SCALARS, INTEGER_OUTPUT};
use fmu_tools::model_description;
use FunnelMRAC::vars::{
    self, Causality, Start, Var, VarType, Variability, CONTROLLER_KIND_TYPE, REFERENCE_SOURCE_TYPE,
};

fn var(name: &str) -> &'static Var {
    vars::by_name(name).unwrap_or_else(|| panic!("{name}: missing"))
}

fn names(causality: Causality) -> BTreeSet<String> {
    vars::variables()
        .iter()
        .filter(|v| v.causality == causality)
        .map(|v| v.name.clone())
        .collect()
}

#[test]
fn inputs_are_continuous_reals_with_start_values() {
    for name in real_inputs() {
        let v = var(&name);
        assert_eq!(
            (v.ty, v.causality, v.variability),
            (VarType::Real, Causality::Input, Variability::Continuous)
        );
        assert!(matches!(v.start, Some(Start::Real(_))), "{name}: no start value");
    }
    assert_eq!(names(Causality::Input), real_inputs().into_iter().collect());
}

#[test]
fn outputs_are_the_issue_list() {
    for name in real_outputs() {
        assert_eq!(
            (var(&name).ty, var(&name).causality),
            (VarType::Real, Causality::Output),
            "{name}"
        );
    }
    assert_eq!(
        (var("funnel.case").ty, var("funnel.case").causality),
        (VarType::Integer, Causality::Output)
    );
    let mut expected: BTreeSet<String> = real_outputs().into_iter().collect();
    expected.insert(INTEGER_OUTPUT.into());
    assert_eq!(names(Causality::Output), expected);
}

#[test]
fn parameters_are_fixed_with_the_shipped_defaults() {
    assert_eq!(var("controller").ty, VarType::Enumeration(&CONTROLLER_KIND_TYPE));
    assert_eq!(var("reference").ty, VarType::Enumeration(&REFERENCE_SOURCE_TYPE));
    for name in ["gains_file", "mission_file"] {
        assert_eq!(var(name).ty, VarType::String, "{name}");
    }
    for name in FUNNEL_SCALARS.iter().chain(&["vehicle.mass", "latency"]) {
        assert_eq!(var(name).ty, VarType::Real, "{name}");
    }
    // Latency compensation is off unless declared, within what the prediction is declared for.
    assert_eq!(var("latency").start, Some(Start::Real(0.0)));
    assert_eq!(
        var("latency").range,
        Some((0.0, funnel_mrac::latency::MAX_LATENCY))
    );
    for v in vars::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        assert_eq!(v.variability, Variability::Fixed, "{}", v.name);
    }
    let items = |ty: &vars::EnumType| ty.items.iter().map(|(n, _)| *n).collect::<BTreeSet<_>>();
    assert_eq!(
        items(&CONTROLLER_KIND_TYPE),
        BTreeSet::from(["funnel", "classical", "baseline"])
    );
    assert_eq!(
        items(&REFERENCE_SOURCE_TYPE),
        BTreeSet::from(["mission", "external"])
    );
    assert_eq!(
        var("controller").start,
        Some(Start::Integer(CONTROLLER_KIND_TYPE.value_of("funnel").unwrap()))
    );
    assert_eq!(
        var("reference").start,
        Some(Start::Integer(REFERENCE_SOURCE_TYPE.value_of("mission").unwrap()))
    );
    // The start values are the numbers of the shipped gains file, so the XML documents the defaults.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/gains/funnel.json");
    let gains: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for name in FUNNEL_SCALARS {
        let want = gains["funnel"][name.trim_start_matches("funnel.")]
            .as_f64()
            .unwrap();
        assert_eq!(var(name).start, Some(Start::Real(want)), "{name}");
    }
    assert_eq!(
        var("vehicle.mass").start,
        Some(Start::Real(gains["vehicle"]["mass"].as_f64().unwrap()))
    );
}

#[test]
fn every_variable_is_described_and_units_are_si() {
    for v in vars::variables() {
        assert!(!v.description.trim().is_empty(), "{} has no description", v.name);
    }
    // Compared by SI base-unit exponents (kg, m, s, rad), not by spelling.
    let si: BTreeMap<&str, [i32; 4]> = BTreeMap::from([
        ("m", [0, 1, 0, 0]),
        ("m/s", [0, 1, -1, 0]),
        ("rad/s", [0, 0, -1, 1]),
        ("N", [1, 1, -2, 0]),
        ("N.m", [1, 2, -2, 0]),
        ("rad", [0, 0, 0, 1]),
        ("kg", [1, 0, 0, 0]),
        ("s", [0, 0, 1, 0]),
    ]);
    let mut expected: Vec<(String, &str)> = Vec::new();
    for (group, unit) in [
        (["pos", "cmd.pos", "ref.pos", "user.pos"], "m"),
        (["vel", "cmd.vel", "ref.vel", "user.vel"], "m/s"),
    ] {
        expected.extend(group.iter().flat_map(|g| xyz(g)).map(|n| (n, unit)));
    }
    expected.extend(xyz("omega").into_iter().map(|n| (n, "rad/s")));
    expected.extend(
        [motors("motor.thrust"), motors("motor.requested")]
            .concat()
            .into_iter()
            .map(|n| (n, "N")),
    );
    expected.push(("u.thrust".into(), "N"));
    expected.extend(xyz("u.moment").into_iter().map(|n| (n, "N.m")));
    expected.extend([
        ("cmd.yaw".into(), "rad"),
        ("user.yaw".into(), "rad"),
        ("vehicle.mass".into(), "kg"),
        ("latency".into(), "s"),
    ]);
    for (name, want) in expected {
        let unit = var(&name).unit.unwrap_or_else(|| panic!("{name} has no unit"));
        let mut got = [0; 4];
        for (base, exponent) in model_description::base_units(unit) {
            got[["kg", "m", "s", "rad"].iter().position(|b| b == base).unwrap()] = *exponent;
        }
        assert_eq!(got, si[want], "{name}: unit {unit}, expected {want}");
    }
    let xml = model_description::generate();
    assert!(model_description::units_in_use()
        .iter()
        .all(|u| xml.contains(&format!("<Unit name=\"{u}\">"))));
    assert!(xml.contains("variableNamingConvention=\"structured\""));
}
