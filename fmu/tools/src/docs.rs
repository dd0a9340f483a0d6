//! The FMU's documentation. fmu/README.md is its one source: prose written by hand, with the interface
//! section (GUID, log categories, variable tables) regenerated from the table between two markers.
//! documentation/index.html inside the FMU is that markdown rendered to HTML.
use std::fmt::Write as _;

use strum::{EnumMessage, VariantArray};

use FunnelMRAC::vars::{self, Causality, LogCategory, Start, Var, VarType};

/// Where the README is committed, relative to the workspace root.
pub const README_PATH: &str = "fmu/README.md";
const SOURCE: &str = include_str!("../../README.md");
const BEGIN: &str = "<!-- BEGIN interface: generated from fmu/src/table.rs by \
                     `cargo run -p funnel-mrac-fmu-tools --bin write-model-description`; do not edit -->";
const END: &str = "<!-- END interface -->";

fn start_text(v: &Var) -> String {
    match (&v.start, v.ty) {
        (None, _) => "—".to_string(),
        (Some(Start::Integer(i)), VarType::Enumeration(ty)) => {
            format!("{i} ({})", ty.item(*i).unwrap_or("?"))
        }
        (Some(Start::String("")), _) => "\"\" (default)".to_string(),
        (Some(Start::String(s)), _) => format!("\"{s}\""),
        (Some(start), _) => crate::model_description::start_text(start),
    }
}

fn type_text(v: &Var) -> String {
    match v.ty {
        VarType::Enumeration(ty) => format!("Enumeration ({})", ty.listing()),
        other => other.to_string(),
    }
}

/// Markdown table cells: `|` would end the cell and `<` would start inline HTML.
fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace('<', "&lt;")
}

/// The generated part of the README.
pub fn interface_markdown() -> String {
    let mut out = format!("GUID of this build: `{}`.\n\n## Log categories\n\n", vars::guid());
    for c in LogCategory::VARIANTS {
        let _ = writeln!(out, "* `{c}`: {}", c.get_message().unwrap_or_default());
    }
    for (heading, causality) in [
        ("Inputs", Causality::Input),
        ("Outputs", Causality::Output),
        ("Parameters", Causality::Parameter),
    ] {
        let _ = write!(
            out,
            "\n## {heading}\n\n| name | vr | type | unit | start | min … max | description |\n"
        );
        out.push_str("|---|---|---|---|---|---|---|\n");
        for v in vars::variables().iter().filter(|v| v.causality == causality) {
            let unit = v.unit.map_or("—".to_string(), |u| u.to_string());
            let range = v
                .range
                .map_or("—".to_string(), |(lo, hi)| format!("{lo:e} … {hi:e}"));
            let (name, description) = (v.name.clone(), v.description.clone());
            let row = [
                name,
                v.vr.to_string(),
                type_text(v),
                unit,
                start_text(v),
                range,
                description,
            ];
            let cells: Vec<_> = row.iter().map(|c| cell(c)).collect();
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        }
    }
    out
}

/// `current` (the README's text) with its interface section regenerated.
pub fn readme(current: &str) -> Result<String, String> {
    let missing = || format!("{README_PATH} must contain the lines\n{BEGIN}\n{END}\n(in this order)");
    let begin = current.find(BEGIN).ok_or_else(missing)? + BEGIN.len();
    let end = current[begin..].find(END).ok_or_else(missing)? + begin;
    Ok(format!(
        "{}\n\n{}\n{}",
        &current[..begin],
        interface_markdown(),
        &current[end..]
    ))
}

/// documentation/index.html: the README (interface regenerated) rendered.
pub fn index_html() -> String {
    let markdown = readme(SOURCE).unwrap_or_else(|_| SOURCE.to_string());
    let parser = pulldown_cmark::Parser::new_ext(&markdown, pulldown_cmark::Options::ENABLE_TABLES);
    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, parser);
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>FunnelMRAC FMU</title>\n\
         <style>body{{font-family:sans-serif;max-width:72em;margin:auto;padding:1em}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:2px 6px;text-align:left}}\
         pre{{background:#f4f4f4;padding:0.5em}}</style>\n</head>\n<body>\n{body}</body>\n</html>\n"
    )
}
