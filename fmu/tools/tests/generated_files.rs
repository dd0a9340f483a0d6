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
