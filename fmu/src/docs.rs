//! The FMU's documentation (fmu/README.md and documentation/index.html), generated from the variable table.
use std::fmt::Write as _;

use crate::model_description::escape;
use crate::vars::{
    self, Causality, LogCategory, Start, Var, VarType, DEFAULT_STEP_SIZE, DEFAULT_STOP_TIME, MODEL_IDENTIFIER,
};

/// Where the generated README is committed, relative to the workspace root.
pub const README_PATH: &str = "fmu/README.md";

/// A block of the document.
enum Block {
    Heading(&'static str),
    Paragraph(String),
    Bullets(Vec<String>),
    Code(String),
    Table(Causality),
}

fn start_text(v: &Var) -> String {
    match (&v.start, v.ty) {
        (None, _) => "—".to_string(),
        (Some(Start::Integer(i)), VarType::Enumeration(ty)) => {
            format!("{i} ({})", ty.item(*i).unwrap_or("?"))
        }
        (Some(Start::Real(x)), _) => x.to_string(),
        (Some(Start::Integer(i)), _) => i.to_string(),
        (Some(Start::String("")), _) => "\"\" (default)".to_string(),
        (Some(Start::String(s)), _) => format!("\"{s}\""),
    }
}

fn type_text(v: &Var) -> String {
    match v.ty {
        VarType::Enumeration(ty) => {
            let items: Vec<_> = ty
                .items
                .iter()
                .enumerate()
                .map(|(i, (n, _))| format!("{} = {n}", i + 1))
                .collect();
            format!("Enumeration ({})", items.join(", "))
        }
        other => other.xml_element().to_string(),
    }
}

fn rows(causality: Causality) -> Vec<[String; 6]> {
    vars::variables()
        .iter()
        .filter(|v| v.causality == causality)
        .map(|v| {
            [
                v.name.clone(),
                v.vr.to_string(),
                type_text(v),
                v.unit.map_or("—".to_string(), |u| u.name().to_string()),
                start_text(v),
                v.description.clone(),
            ]
        })
        .collect()
}

const HEADER: [&str; 6] = ["name", "vr", "type", "unit", "start", "description"];

fn blocks() -> Vec<Block> {
    use Block::*;
    let categories = LogCategory::ALL
        .iter()
        .map(|c| format!("`{}`: {}", c.name(), c.description()))
        .collect();
    vec![
        Paragraph(format!(
            "`{MODEL_IDENTIFIER}.fmu` is the robust multi-constraint funnel MRAC flight controller of the X8 \
             octocopter as an FMI 2.0 Co-Simulation FMU (Linux x86-64), GUID `{}`. It runs the controller \
             core (crate `funnel_mrac`) once per `fmi2DoStep`, with the step size as the controller's time \
             step (forward Euler; the reference rate is 200 Hz, h = {DEFAULT_STEP_SIZE} s).",
            vars::guid()
        )),
        Heading("Build and check"),
        Code(
            "make fmu        # writes build/FunnelMRAC.fmu\n\
             make fmu-check  # fmpy validate + fmutool -check\n\
             cargo test -p funnel-mrac-fmu   # the exported functions driven from Rust"
                .to_string(),
        ),
        Paragraph(
            "The variable table in `fmu/src/vars.rs` generates modelDescription/modelDescription.xml, this \
             README and documentation/index.html; after changing it run \
             `cargo run -p funnel-mrac-fmu --bin write-model-description` (a test fails while the committed \
             files are stale). The GUID is a hash of the table, so the binary and the XML cannot disagree."
                .to_string(),
        ),
        Heading("Run it"),
        Paragraph(format!(
            "Always pass the output interval: fmpy otherwise doubles the DefaultExperiment step size to \
             0.04 s for the {DEFAULT_STOP_TIME} s run."
        )),
        Code(format!(
            ".venv/bin/fmpy simulate build/FunnelMRAC.fmu --output-interval {DEFAULT_STEP_SIZE} --stop-time {DEFAULT_STOP_TIME}\n\
             .venv/bin/fmpy simulate build/FunnelMRAC.fmu --output-interval {DEFAULT_STEP_SIZE} \\\n    \
             --start-values funnel.delta3 0.2 vehicle.mass 2.1 --output-file out.csv"
        )),
        Code(format!(
            "import fmpy\n\
             result = fmpy.simulate_fmu(\"build/FunnelMRAC.fmu\", output_interval={DEFAULT_STEP_SIZE},\n    \
             start_values={{\"reference\": 2, \"pos.z\": -1.0}})\n\
             print(result[\"motor.thrust[1]\"][-1])"
        )),
        Paragraph(
            "In a closed loop (sim/ does this with the exudyn plant): in initialization mode set the \
             parameters and the first measurement; after fmi2ExitInitializationMode, per step k: set the \
             measurement inputs at t_k, call fmi2DoStep(t_k, h), read motor.thrust[1..8] and apply them \
             over [t_k, t_k + h]."
                .to_string(),
        ),
        Heading("Semantics"),
        Bullets(vec![
            "Outputs after fmi2DoStep(t, h) are the controller tick at t, computed from the inputs set before \
             the call. Before the first step (initialization mode, and right after \
             fmi2ExitInitializationMode) they are that same tick evaluated without advancing the controller \
             state."
                .to_string(),
            "The mission is sampled at the time elapsed since startTime.".to_string(),
            "yaw_reference = smooth (default): the yaw reference (user.yaw and the rate and acceleration the \
             inner loop uses) starts at rest at the measured yaw and is C² in value, rate and acceleration: \
             it is the raw target plus an offset that absorbs every step of the target (the tangent rule's \
             step out of the low-speed hold, a reversal of the path, the hold after the last waypoint, every \
             change of cmd.yaw, taken the short way round ±π) and decays through a triple pole at 10 rad/s. \
             yaw_reference = tangent_step: the reference simulator's rule as it is — the tangent heading \
             atan2(v_y, v_x), held while ‖v_xy‖ < 1e-5 m/s (from 0) and after the last waypoint; cmd.yaw with \
             zero rate and acceleration — which steps by 0.11 rad at t = 0.015 s on the lemniscate."
                .to_string(),
            "A parameter overrides the gains file only if the master set it. gains_file = \"\" selects \
             resources/gains/<controller>.json, mission_file = \"\" resources/missions/lemniscate.json; \
             relative paths are tried in the working directory, then in resources/. After \
             fmi2ExitInitializationMode every parameter reads back the value in force (before, the value set \
             or the start value)."
                .to_string(),
            "Invalid parameters make fmi2ExitInitializationMode return fmi2Error with a message that names \
             the parameter and the rule it breaks (e.g. `funnel.delta3` must be > `funnel.delta2`)."
                .to_string(),
            "fmi2SetReal rejects NaN/Inf (fmi2Error naming the variable; nothing is stored). Inputs can be set \
             in the instantiated state (fmpy sets input start values there), in initialization mode and \
             between steps; parameters only before fmi2ExitInitializationMode."
                .to_string(),
            "fmi2DoStep needs h > 0 and a communication point equal to the end of the previous step \
             (relative tolerance 1e-9); the step size may vary. A step longer than 5 ms is split into \
             ⌈h / 5 ms⌉ equal controller ticks with the inputs held, and the outputs are those of the last \
             tick (the internal forward-Euler dynamics are only stable for short ticks). When the funnel constraint H drops to 0 \
             or below, fmi2DoStep returns fmi2Warning and logs it once per run."
                .to_string(),
            "Any fmi2Error puts the instance into the error state (FMI 2.0.5 §2.1.3): only Get*, the \
             FMU-state functions, fmi2Reset and fmi2FreeInstance are then legal. fmi2Reset returns to the \
             instantiated state with every start value; fmi2SetFMUstate with a state saved earlier also \
             recovers the instance. A panic inside the FMU becomes fmi2Fatal."
                .to_string(),
            "FMU state: fmi2GetFMUstate/fmi2SetFMUstate and (de)serialization save everything (controller \
             state, inputs, parameters, time, state machine, the H warning latch); a restored state \
             continues bit-identically. A serialized state carries a magic, a format version, the GUID, its \
             length and a CRC-32: a truncated or corrupted one is rejected with fmi2Error."
                .to_string(),
            "Unsupported optional functions (directional derivatives, input/output derivatives, \
             fmi2CancelStep) return fmi2Error with a log message. fmi2GetRealStatus answers \
             fmi2LastSuccessfulTime and fmi2GetBooleanStatus fmi2Terminated (always false); other status \
             kinds return fmi2Discard."
                .to_string(),
        ]),
        Heading("Log categories"),
        Paragraph(
            "Errors and fatal errors are always logged; the other categories follow loggingOn and \
             fmi2SetDebugLogging: no categories switches all of them, (on, list) outputs only the listed \
             ones, (off, list) silences the listed ones; logAll stands for every category."
                .to_string(),
        ),
        Bullets(categories),
        Heading("Inputs"),
        Table(Causality::Input),
        Heading("Outputs"),
        Table(Causality::Output),
        Heading("Parameters"),
        Table(Causality::Parameter),
    ]
}

fn markdown_cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// fmu/README.md.
pub fn readme() -> String {
    let mut out = String::from(
        "# FunnelMRAC FMU\n\n<!-- Generated from fmu/src/docs.rs and fmu/src/vars.rs by \
         `cargo run -p funnel-mrac-fmu --bin write-model-description`; do not edit. -->\n\n",
    );
    for block in blocks() {
        match block {
            Block::Heading(h) => {
                let _ = writeln!(out, "## {h}\n");
            }
            Block::Paragraph(p) => {
                let _ = writeln!(out, "{p}\n");
            }
            Block::Bullets(items) => {
                for item in items {
                    let _ = writeln!(out, "* {item}");
                }
                out.push('\n');
            }
            Block::Code(code) => {
                let _ = writeln!(out, "```\n{code}\n```\n");
            }
            Block::Table(causality) => {
                let _ = writeln!(out, "| {} |", HEADER.join(" | "));
                let _ = writeln!(out, "|{}", "---|".repeat(HEADER.len()));
                for row in rows(causality) {
                    let cells: Vec<_> = row.iter().map(|c| markdown_cell(c)).collect();
                    let _ = writeln!(out, "| {} |", cells.join(" | "));
                }
                out.push('\n');
            }
        }
    }
    out
}

/// Inline `code` spans become <code> in HTML.
fn html_inline(text: &str) -> String {
    let escaped = escape(text);
    let mut out = String::new();
    for (i, part) in escaped.split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{part}</code>");
        } else {
            out.push_str(part);
        }
    }
    out
}

/// documentation/index.html.
pub fn index_html() -> String {
    let mut out = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>FunnelMRAC FMU</title>\n\
         <style>body{font-family:sans-serif;max-width:72em;margin:auto;padding:1em}\
         table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;text-align:left}\
         pre{background:#f4f4f4;padding:0.5em}</style>\n</head>\n<body>\n<h1>FunnelMRAC FMU</h1>\n",
    );
    for block in blocks() {
        match block {
            Block::Heading(h) => {
                let _ = writeln!(out, "<h2>{}</h2>", escape(h));
            }
            Block::Paragraph(p) => {
                let _ = writeln!(out, "<p>{}</p>", html_inline(&p));
            }
            Block::Bullets(items) => {
                out.push_str("<ul>\n");
                for item in items {
                    let _ = writeln!(out, "<li>{}</li>", html_inline(&item));
                }
                out.push_str("</ul>\n");
            }
            Block::Code(code) => {
                let _ = writeln!(out, "<pre>{}</pre>", escape(&code));
            }
            Block::Table(causality) => {
                out.push_str("<table>\n<tr>");
                for h in HEADER {
                    let _ = write!(out, "<th>{h}</th>");
                }
                out.push_str("</tr>\n");
                for row in rows(causality) {
                    out.push_str("<tr>");
                    for cell in row {
                        let _ = write!(out, "<td>{}</td>", escape(&cell));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>\n");
            }
        }
    }
    out.push_str("</body>\n</html>\n");
    out
}
