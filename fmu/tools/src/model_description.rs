//! Writes modelDescription.xml from the variable table, for FMI 2.0 ([`generate`]) and FMI 3.0
//! ([`generate_fmi3`]); the two share every row, unit, enumeration and log category.
//!
//! Hand-written rather than via fmi-schema: that crate always emits empty ModelStructure lists (invalid
//! against the XSD) and cannot put units on variables (fmu/README.md, "FMI 3.0", for the FMI 3.0 side). The
//! output is deterministic (no generation date) so that the committed copy can be compared byte for byte.
use std::fmt::Write as _;

use strum::{EnumMessage, VariantArray};

use FunnelMRAC::airframe;
use FunnelMRAC::dialect::{self, fmi3_text, CAPABILITIES_FMI3, TICK_INTERVAL, TICK_VR, TIME_VR};
use FunnelMRAC::fmi3::Fmi3Type;
use FunnelMRAC::vars::{
    self, Causality, Initial, LogCategory, Start, Unit, Var, VarType, CAPABILITIES, DEFAULT_START_TIME,
    DEFAULT_STEP_SIZE, DEFAULT_STOP_TIME, ENUM_TYPES, MODEL_IDENTIFIER, VERSION,
};

/// Where the committed copy lives, relative to the workspace root: `modelDescription/` for the X8,
/// `modelDescription/<airframe>/` for any other airframe.
pub fn committed_path() -> String {
    match airframe::NAME {
        "x8" => "modelDescription/modelDescription.xml".to_string(),
        name => format!("modelDescription/{name}/modelDescription.xml"),
    }
}

/// Where the committed FMI 3.0 copy lives: `modelDescription/fmi3/` for the X8, `modelDescription/fmi3/<airframe>/`
/// for any other airframe.
pub fn committed_path_fmi3() -> String {
    match airframe::NAME {
        "x8" => "modelDescription/fmi3/modelDescription.xml".to_string(),
        name => format!("modelDescription/fmi3/{name}/modelDescription.xml"),
    }
}

/// The model's `description` attribute.
pub fn model_description() -> String {
    let vehicle = match airframe::NAME {
        "x8" => "the X8 octocopter".to_string(),
        name => format!("the airframe `{name}` ({} motors)", airframe::MOTORS),
    };
    format!("Robust multi-constraint funnel MRAC flight controller for {vehicle} (Theorem IV.1)")
}

/// The units used by any variable, in declaration order.
pub fn units_in_use() -> Vec<Unit> {
    let mut units: Vec<Unit> = vars::variables().iter().filter_map(|v| v.unit).collect();
    units.sort();
    units.dedup();
    units
}

/// (base unit, exponent) pairs of a unit's `<BaseUnit>`.
pub fn base_units(unit: Unit) -> &'static [(&'static str, i32)] {
    match unit {
        Unit::Metre => &[("m", 1)],
        Unit::MetrePerSecond => &[("m", 1), ("s", -1)],
        Unit::MetrePerSecondSquared => &[("m", 1), ("s", -2)],
        Unit::Radian => &[("rad", 1)],
        Unit::RadianPerSecond => &[("rad", 1), ("s", -1)],
        Unit::Newton => &[("kg", 1), ("m", 1), ("s", -2)],
        Unit::NewtonMetre => &[("kg", 1), ("m", 2), ("s", -2)],
        Unit::Kilogram => &[("kg", 1)],
        Unit::Second => &[("s", 1)],
    }
}

/// A start value as the modelDescription writes it (unescaped).
pub fn start_text(start: &Start) -> String {
    match start {
        Start::Real(x) => x.to_string(),
        Start::Integer(i) => i.to_string(),
        Start::Boolean(b) => b.to_string(),
        Start::String(s) => s.to_string(),
    }
}

/// XML attribute escaping (`& < > "`).
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(ch),
        }
    }
    out
}

fn scalar_variable(out: &mut String, v: &Var) {
    let _ = write!(
        out,
        "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        escape(&v.name),
        v.vr,
        escape(&v.description),
        v.causality,
        v.variability
    );
    if let Some(initial) = v.initial {
        let _ = write!(out, " initial=\"{initial}\"");
    }
    out.push_str(">\n      <");
    let _ = write!(out, "{}", v.ty);
    if let VarType::Enumeration(ty) = v.ty {
        let _ = write!(out, " declaredType=\"{}\"", ty.name);
    }
    if let Some(unit) = v.unit {
        let _ = write!(out, " unit=\"{}\"", escape(unit.into()));
    }
    if let Some((min, max)) = v.range {
        let _ = write!(out, " min=\"{min:e}\" max=\"{max:e}\"");
    }
    if let Some(start) = &v.start {
        let _ = write!(out, " start=\"{}\"", escape(&start_text(start)));
    }
    out.push_str("/>\n    </ScalarVariable>\n");
}

/// The complete modelDescription.xml text.
pub fn generate() -> String {
    let vars = vars::variables();
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    // XML comments may not contain "--", so the command is named, not quoted.
    out.push_str(
        "<!-- Generated from fmu/src/table.rs by the write-model-description binary of funnel-mrac-fmu-tools; do not edit. -->\n",
    );
    let _ = writeln!(
        out,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{MODEL_IDENTIFIER}\" guid=\"{}\" description=\"{}\" \
         author=\"funnel-mrac\" version=\"{}\" generationTool=\"funnel-mrac-fmu {}\" \
         variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        vars::guid(),
        escape(&model_description()),
        VERSION,
        VERSION,
    );
    let _ = write!(out, "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\"");
    for (flag, on) in CAPABILITIES {
        let _ = write!(out, "\n    {flag}=\"{on}\"");
    }
    out.push_str("/>\n");

    unit_definitions(&mut out);

    out.push_str("  <TypeDefinitions>\n");
    for ty in ENUM_TYPES {
        let _ = writeln!(out, "    <SimpleType name=\"{}\">\n      <Enumeration>", ty.name);
        for (i, (item, description)) in ty.items.iter().enumerate() {
            let _ = writeln!(
                out,
                "        <Item name=\"{item}\" value=\"{}\" description=\"{}\"/>",
                i + 1,
                escape(description)
            );
        }
        out.push_str("      </Enumeration>\n    </SimpleType>\n");
    }
    out.push_str("  </TypeDefinitions>\n");

    log_categories_and_experiment(&mut out, |text| text.to_string());

    out.push_str("  <ModelVariables>\n");
    for (i, v) in vars.iter().enumerate() {
        let _ = writeln!(out, "    <!-- index {} -->", i + 1);
        scalar_variable(&mut out, v);
    }
    out.push_str("  </ModelVariables>\n");

    out.push_str("  <ModelStructure>\n    <Outputs>\n");
    // After fmi2DoStep(t, h) the outputs depend on the inputs set before that call, not on inputs set
    // afterwards: there is no direct feedthrough at a communication point, hence the empty lists.
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(
            out,
            "      <Unknown index=\"{}\" dependencies=\"\"/>",
            v.vr as usize + 1
        );
    }
    out.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    // In initialization mode the outputs are computed from the inputs and parameters: the dependency
    // list is left out, which means "depends on all of them".
    for v in vars
        .iter()
        .filter(|v| v.causality == Causality::Output && v.initial == Some(Initial::Calculated))
    {
        let _ = writeln!(out, "      <Unknown index=\"{}\"/>", v.vr as usize + 1);
    }
    out.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    out
}

fn unit_definitions(out: &mut String) {
    out.push_str("  <UnitDefinitions>\n");
    for unit in units_in_use() {
        let _ = write!(
            out,
            "    <Unit name=\"{}\">\n      <BaseUnit",
            escape(unit.into())
        );
        for (base, exponent) in base_units(unit) {
            let _ = write!(out, " {base}=\"{exponent}\"");
        }
        out.push_str("/>\n    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

/// `<LogCategories>` and `<DefaultExperiment>`; `text` puts a description in the interface's terms.
fn log_categories_and_experiment(out: &mut String, text: impl Fn(&str) -> String) {
    out.push_str("  <LogCategories>\n");
    for c in LogCategory::VARIANTS {
        let _ = writeln!(
            out,
            "    <Category name=\"{}\" description=\"{}\"/>",
            c,
            escape(&text(c.get_message().unwrap_or_default()))
        );
    }
    out.push_str("  </LogCategories>\n");
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"{DEFAULT_START_TIME}\" stopTime=\"{DEFAULT_STOP_TIME}\" stepSize=\"{DEFAULT_STEP_SIZE}\"/>"
    );
}

/// The FMI 3.0 `<Float64Type>` that carries a unit. A Float64 variable names its unit through its declared type
/// rather than a `unit` attribute: both are FMI 3.0, and the `fmi` crate's schema (0.8) refuses the attribute.
pub fn unit_type_name(unit: Unit) -> String {
    format!("{unit:?}")
}

/// One row as an FMI 3.0 variable element: the type is the element, a String's start a child element.
fn variable_fmi3(out: &mut String, v: &Var) {
    let element = match v.ty {
        VarType::Enumeration(_) => "Enumeration",
        other => Fmi3Type::of(other).name(),
    };
    let _ = write!(
        out,
        "    <{element} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        escape(&v.name),
        v.vr,
        escape(&fmi3_text(&v.description)),
        v.causality,
        v.variability
    );
    if let Some(initial) = v.initial {
        let _ = write!(out, " initial=\"{initial}\"");
    }
    if let VarType::Enumeration(ty) = v.ty {
        let _ = write!(out, " declaredType=\"{}\"", ty.name);
    }
    if let Some(unit) = v.unit {
        let _ = write!(out, " declaredType=\"{}\"", unit_type_name(unit));
    }
    if let Some((min, max)) = v.range {
        let _ = write!(out, " min=\"{min:e}\" max=\"{max:e}\"");
    }
    match &v.start {
        Some(Start::String(s)) => {
            let _ = writeln!(out, ">\n      <Start value=\"{}\"/>\n    </{element}>", escape(s));
        }
        Some(start) => {
            let _ = writeln!(out, " start=\"{}\"/>", escape(&start_text(start)));
        }
        None => out.push_str("/>\n"),
    }
}

/// The complete FMI 3.0 modelDescription.xml text: the same rows as [`generate`], plus `time` and the clock
/// `tick` (fmu/README.md, "FMI 3.0").
pub fn generate_fmi3() -> String {
    let vars = vars::variables();
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str(
        "<!-- Generated from fmu/src/table.rs by the write-model-description binary of funnel-mrac-fmu-tools; do not edit. -->\n",
    );
    let _ = writeln!(
        out,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{MODEL_IDENTIFIER}\" instantiationToken=\"{}\" \
         description=\"{}\" author=\"funnel-mrac\" version=\"{}\" generationTool=\"funnel-mrac-fmu {}\" \
         variableNamingConvention=\"structured\">",
        dialect::instantiation_token(),
        escape(&model_description()),
        VERSION,
        VERSION,
    );
    let _ = write!(out, "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\"");
    for (flag, on) in CAPABILITIES_FMI3 {
        let _ = write!(out, "\n    {flag}=\"{on}\"");
    }
    out.push_str("/>\n");
    unit_definitions(&mut out);
    out.push_str("  <TypeDefinitions>\n");
    for unit in units_in_use() {
        let _ = writeln!(
            out,
            "    <Float64Type name=\"{}\" unit=\"{}\"/>",
            unit_type_name(unit),
            escape(unit.into())
        );
    }
    for ty in ENUM_TYPES {
        let _ = writeln!(out, "    <EnumerationType name=\"{}\">", ty.name);
        for (i, (item, description)) in ty.items.iter().enumerate() {
            let _ = writeln!(
                out,
                "      <Item name=\"{item}\" value=\"{}\" description=\"{}\"/>",
                i + 1,
                escape(description)
            );
        }
        out.push_str("    </EnumerationType>\n");
    }
    out.push_str("  </TypeDefinitions>\n");
    log_categories_and_experiment(&mut out, fmi3_text);

    out.push_str("  <ModelVariables>\n");
    let _ = writeln!(
        out,
        "    <Float64 name=\"time\" valueReference=\"{TIME_VR}\" description=\"simulation time\" \
         causality=\"independent\" variability=\"continuous\"/>"
    );
    for v in vars {
        variable_fmi3(&mut out, v);
    }
    let _ = writeln!(
        out,
        "    <Clock name=\"tick\" valueReference=\"{TICK_VR}\" description=\"the controller's tick: activated in \
         Event Mode at time t, the outputs are the tick at t from the inputs set in that event\" causality=\"input\" \
         variability=\"discrete\" intervalVariability=\"constant\" intervalDecimal=\"{TICK_INTERVAL}\"/>"
    );
    out.push_str("  </ModelVariables>\n");

    out.push_str("  <ModelStructure>\n");
    // In Event Mode the tick at t reads the inputs set in that event, so every output depends on the inputs
    // (without Event Mode, outputs after fmi3DoStep(t, h) depend on the inputs set before the call, as in FMI 2.0).
    let inputs: Vec<String> = vars
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.vr.to_string())
        .collect();
    let inputs = inputs.join(" ");
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(
            out,
            "    <Output valueReference=\"{}\" dependencies=\"{inputs}\"/>",
            v.vr
        );
    }
    for v in vars
        .iter()
        .filter(|v| v.causality == Causality::Output && v.initial == Some(Initial::Calculated))
    {
        let _ = writeln!(out, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
