//! The committed modelDescription.xml and the interface section of fmu/README.md must be what the variable
//! table generates; documentation/index.html is the README rendered.
use std::path::Path;

use fmu_tools::{docs, model_description};
use FunnelMRAC::vars;

fn committed(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

const REGENERATE: &str =
    "run `cargo run -p funnel-mrac-fmu-tools --bin write-model-description` and commit the result";

#[test]
fn committed_model_description_is_current() {
    assert!(
        committed(&model_description::committed_path()) == model_description::generate(),
        "{} is stale: {REGENERATE}",
        model_description::committed_path()
    );
}

#[test]
fn committed_fmi3_model_description_is_current() {
    assert!(
        committed(&model_description::committed_path_fmi3()) == model_description::generate_fmi3(),
        "{} is stale: {REGENERATE}",
        model_description::committed_path_fmi3()
    );
}

/// One table drives both interfaces: every row appears in both modelDescriptions with the same name, value
/// reference, causality, variability, unit, range and start, and the FMI 3.0 one adds only `time` and `tick`.
#[test]
fn both_model_descriptions_declare_the_same_rows() {
    let (two, three) = (model_description::generate(), model_description::generate_fmi3());
    for v in vars::variables() {
        let head = |xml: &str, open: &str| -> String {
            let needle = format!("{open} name=\"{}\" valueReference=\"{}\"", v.name, v.vr);
            let at = xml
                .find(&needle)
                .unwrap_or_else(|| panic!("{}: missing in {open}", v.name));
            let end = at + xml[at..].find("/>").expect("an element ends");
            xml[at..end].to_string()
        };
        let element2 = head(&two, "<ScalarVariable");
        let element3 = head(&three, &format!("<{}", three_element(v)));
        for attribute in [
            "causality",
            "variability",
            "initial",
            "unit",
            "min",
            "max",
            "start",
            "declaredType",
        ] {
            let value = |element: &str| {
                let key = format!(" {attribute}=\"");
                element.find(&key).map(|at| {
                    let rest = &element[at + key.len()..];
                    rest[..rest.find('"').expect("a quoted value")].to_string()
                })
            };
            let (a, mut b) = (value(&element2), value(&element3));
            // FMI 3.0 names a Float64's unit through its declared type (model_description::unit_type_name).
            if let (Some(unit), "unit" | "declaredType") = (v.unit, attribute) {
                let declared = format!(
                    "<Float64Type name=\"{}\" unit=\"{unit}\"/>",
                    model_description::unit_type_name(unit)
                );
                assert!(three.contains(&declared), "{}: {declared} missing", v.name);
                b = if attribute == "unit" {
                    Some(unit.to_string())
                } else {
                    a.clone()
                };
            }
            // A String's start is a <Start> child in FMI 3.0.
            if attribute == "start" && v.ty == vars::VarType::String {
                assert!(three.contains(&format!("<Start value=\"{}\"/>", a.clone().unwrap_or_default())));
                continue;
            }
            assert_eq!(
                a, b,
                "{}: {attribute} differs between the FMI 2.0 and FMI 3.0 modelDescriptions",
                v.name
            );
        }
    }
    let count = |xml: &str| {
        let variables = &xml[..xml.find("<ModelStructure>").expect("a ModelStructure")];
        variables.matches(" valueReference=\"").count()
    };
    assert_eq!(count(&two), vars::variables().len());
    assert_eq!(
        count(&three),
        vars::variables().len() + 2,
        "FMI 3.0 adds time and tick only"
    );
    assert!(
        !three.contains("fmi2"),
        "the FMI 3.0 modelDescription names FMI 2.0 functions"
    );
}

fn three_element(v: &vars::Var) -> &'static str {
    match v.ty {
        vars::VarType::Enumeration(_) => "Enumeration",
        other => FunnelMRAC::fmi3::Fmi3Type::of(other).name(),
    }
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
