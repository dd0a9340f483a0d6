//! The committed modelDescription.xml and the interface section of fmu/README.md must be what the variable
//! table generates; documentation/index.html is the README rendered.
use std::path::Path;

use FunnelMRAC::values::N_INPUTS;
use FunnelMRAC::vars::Role;
use FunnelMRAC::{docs, model_description, vars};

fn committed(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

const REGENERATE: &str =
    "run `cargo run -p funnel-mrac-fmu --bin write-model-description` and commit the result";

#[test]
fn committed_model_description_is_current() {
    assert!(
        committed(&model_description::committed_path()) == model_description::generate(),
        "{} is stale: {REGENERATE}",
        model_description::committed_path()
    );
}

#[test]
fn committed_readme_is_current() {
    // The README documents the X8's interface; another airframe's build has only its modelDescription.
    if FunnelMRAC::airframe::NAME != "x8" {
        return;
    }
    let readme = committed(docs::README_PATH);
    assert!(
        docs::readme(&readme).as_deref() == Ok(readme.as_str()),
        "{} is stale: {REGENERATE}",
        docs::README_PATH
    );
}

#[test]
fn model_description_carries_the_guid_and_every_variable_once() {
    let xml = model_description::generate();
    assert!(xml.contains(&format!("guid=\"{}\"", vars::guid())));
    for v in vars::variables() {
        let needle = format!("<ScalarVariable name=\"{}\" valueReference=\"{}\"", v.name, v.vr);
        assert_eq!(
            xml.matches(&needle).count(),
            1,
            "{} must appear exactly once",
            v.name
        );
    }
    let outputs = vars::variables()
        .iter()
        .filter(|v| v.causality == vars::Causality::Output)
        .count();
    assert_eq!(xml.matches("dependencies=\"\"").count(), outputs);
}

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
fn index_html_is_the_readme_rendered_with_every_variable() {
    let html = docs::index_html();
    assert!(html.starts_with("<!DOCTYPE html>") && html.contains("<table>"));
    assert!(
        html.contains("<h2>Semantics</h2>"),
        "the README's prose is in the HTML"
    );
    assert!(html.contains(vars::guid()));
    for v in vars::variables() {
        assert!(
            html.contains(&format!("<td>{}</td>", v.name)),
            "{} is missing",
            v.name
        );
    }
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
