//! What FMI 3.0 adds to, or names differently in, the one interface of the variable table: the two variables
//! only FMI 3.0 has (the independent `time` and the controller's tick as a clock), the Co-Simulation capability
//! flags, the instantiation token, and the FMI 3.0 names of the FMI 2.0 terms the model's messages and the
//! table's descriptions use.
//!
//! The model speaks FMI 2.0 (its messages name `fmi2DoStep`, `fmi2SetReal`, `stepComplete`, …); an FMI 3.0
//! instance's messages and the FMI 3.0 modelDescription pass through [`fmi3_text`], so both interfaces share
//! every rule and every message, and the FMI 2.0 FMU stays exactly as it was.
use crate::clock::MAX_TICK;
use crate::global::Global;

/// The value reference of `time`, FMI 3.0's required independent variable. The table's rows are numbered
/// from 0 by row, so the two FMI 3.0-only variables sit far above them: no row added later can collide.
pub const TIME_VR: u32 = 1_000_000;
/// The value reference of the clock `tick`.
pub const TICK_VR: u32 = 1_000_001;
/// The tick's interval: the controller's design rate (`intervalVariability = "constant"`).
pub const TICK_INTERVAL: f64 = MAX_TICK;

/// `<CoSimulation>` capability flags of the FMI 3.0 modelDescription. Hashed into the instantiation token.
pub const CAPABILITIES_FMI3: &[(&str, bool)] = &[
    ("needsExecutionTool", false),
    ("canBeInstantiatedOnlyOncePerProcess", false),
    ("canGetAndSetFMUState", true),
    ("canSerializeFMUState", true),
    ("providesDirectionalDerivatives", false),
    ("providesAdjointDerivatives", false),
    ("providesPerElementDependencies", false),
    ("canHandleVariableCommunicationStepSize", true),
    ("hasEventMode", true),
    ("providesIntermediateUpdate", false),
    ("mightReturnEarlyFromDoStep", false),
    ("canReturnEarlyAfterIntermediateUpdate", false),
    ("providesEvaluateDiscreteStates", false),
];

/// FMI 2.0 term → its FMI 3.0 name, for every FMI 2.0 term the model's messages and the table's text use
/// (fmu/tests/fmi3.rs checks that every `fmi2…` word in fmu/src is here). Integer parameters are the
/// enumerations, which FMI 3.0 reads and writes as Int64; the one Integer output (`funnel.case`) is read with
/// fmi3GetInt32, so a message of fmi2GetInteger (only ever about that output) becomes fmi3GetInt32.
const NAMES: &[(&str, &str)] = &[
    ("fmi2DoStep", "fmi3DoStep"),
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
    ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
    ("fmi2SetFMUstate", "fmi3SetFMUState"),
    ("fmi2GetFMUstate", "fmi3GetFMUState"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2FreeInstance", "fmi3FreeInstance"),
    ("fmi2Reset", "fmi3Reset"),
    ("fmi2SetDebugLogging", "fmi3SetDebugLogging"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt64"),
    ("fmi2GetBoolean", "fmi3GetBoolean"),
    ("fmi2SetBoolean", "fmi3SetBoolean"),
    ("fmi2GetString", "fmi3GetString"),
    ("fmi2SetString", "fmi3SetString"),
    ("fmi2OK", "fmi3OK"),
    ("fmi2Warning", "fmi3Warning"),
    ("fmi2Discard", "fmi3Discard"),
    ("fmi2Error", "fmi3Error"),
    ("fmi2Fatal", "fmi3Fatal"),
    // State names (FMI 3.0 §3.2 / §4.2): Co-Simulation's stepComplete is FMI 3.0's Step Mode.
    ("stepComplete", "stepMode"),
];

/// The FMI 2.0 terms [`fmi3_text`] renames.
pub fn fmi2_terms() -> impl Iterator<Item = &'static str> {
    NAMES.iter().map(|(two, _)| *two)
}

/// `text` with every FMI 2.0 term of [`NAMES`] replaced by its FMI 3.0 name (whole words only).
pub fn fmi3_text(text: &str) -> String {
    if !(text.contains("fmi2") || text.contains("stepComplete")) {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len() + 16);
    let mut rest = text;
    while let Some(at) = rest.find(|c: char| c.is_ascii_alphanumeric()) {
        out.push_str(&rest[..at]);
        let word_len = rest[at..]
            .find(|c: char| !c.is_ascii_alphanumeric())
            .unwrap_or(rest.len() - at);
        let word = &rest[at..at + word_len];
        let renamed = NAMES
            .iter()
            .find(|(two, _)| *two == word)
            .map(|(_, three)| *three);
        out.push_str(renamed.unwrap_or(word));
        rest = &rest[at + word_len..];
    }
    out.push_str(rest);
    out
}

/// The instantiationToken written into the FMI 3.0 modelDescription and checked by
/// fmi3InstantiateCoSimulation: a name-based (v5) UUID of the interface (the GUID's text) and of what FMI 3.0
/// adds to it. A serialized FMU state carries the GUID, the identity of the model behind both interfaces.
pub(crate) static TOKEN: Global<String> = Global::new();

pub fn instantiation_token() -> &'static str {
    TOKEN.get_or_init(|| {
        let mut text = format!("fmi3\n{}", crate::vars::guid());
        text += &format!("\ntime={TIME_VR}\ntick={TICK_VR}|{TICK_INTERVAL}");
        for (flag, on) in CAPABILITIES_FMI3 {
            text += &format!("\n{flag}={on}");
        }
        let id = uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_OID, text.as_bytes());
        format!("{{{id}}}")
    })
}

/// Whether `elapsed` (time since startTime) is a tick time `k · TICK_INTERVAL`, within the communication-time
/// tolerance: an FMI 3.0 step that ends there asks for event handling, so that an importer with event mode sets
/// the measurements and reads the thrusts of that tick in the event.
pub fn is_tick_time(elapsed: f64) -> bool {
    let k = (elapsed / TICK_INTERVAL).round();
    k >= 0.0 && crate::clock::times_match(elapsed, k * TICK_INTERVAL)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmi2_terms_become_fmi3_names_as_whole_words_only() {
        assert_eq!(
            fmi3_text("fmi2DoStep: not allowed in state stepComplete; fmi2DoStepX stays"),
            "fmi3DoStep: not allowed in state stepMode; fmi2DoStepX stays"
        );
        assert_eq!(fmi3_text("`motor.thrust[1]` = NaN"), "`motor.thrust[1]` = NaN");
        assert_eq!(fmi3_text("fmi2Warning."), "fmi3Warning.");
    }

    #[test]
    fn tick_times_are_the_multiples_of_the_interval() {
        assert!(is_tick_time(0.0) && is_tick_time(0.005) && is_tick_time(21.5));
        assert!(is_tick_time(0.1 + 0.2 - 0.3 + 0.005));
        assert!(!is_tick_time(0.0025) && !is_tick_time(0.0051) && !is_tick_time(-0.005));
    }
}
