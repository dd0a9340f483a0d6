//! The airframe this FMU is built for (fmu/build.rs embeds it, `make fmu AIRFRAME=…`): its motor count sizes the
//! `motor.*[i]` variables, its file and default gains ship in resources/, and the controller flies
//! `resources/airframe.json`, which must have as many motors as the interface.
use funnel_mrac::{Airframe, ConfigError, ControllerKind, Gains};

include!(concat!(env!("OUT_DIR"), "/airframe.rs"));

/// The airframe file inside resources/.
pub const RESOURCE: &str = "airframe.json";

/// The built-in copy of the airframe file.
pub fn embedded() -> Result<Airframe, ConfigError> {
    Airframe::from_json_str(AIRFRAME_JSON)
}

/// The built-in default gains of `kind` for this airframe (baseline: the classical file with adaptation off).
pub fn default_gains(kind: ControllerKind) -> Gains {
    default_gains_checked(kind).expect("the embedded gains are valid (the packager checks them)")
}

pub fn default_gains_checked(kind: ControllerKind) -> Result<Gains, ConfigError> {
    let text = match kind {
        ControllerKind::Funnel => FUNNEL_GAINS_JSON,
        ControllerKind::Classical | ControllerKind::Baseline => CLASSICAL_GAINS_JSON,
    };
    let mut gains = Gains::from_json_str(text)?;
    gains.controller = kind;
    Ok(gains)
}

/// Refuses an airframe whose motor count is not the interface's: the FMI variables cannot change at run time.
pub fn check_motor_count(airframe: &Airframe) -> Result<(), ConfigError> {
    let n = airframe.motor_count();
    if n == MOTORS {
        return Ok(());
    }
    Err(ConfigError::new(
        "motors",
        format!(
            "airframe `{}` has {n} motors, but this FMU was built for `{NAME}` with {MOTORS} (motor.thrust[1..{MOTORS}]); \
             build an FMU for it with `make fmu AIRFRAME=<name or file>`",
            airframe.name
        ),
    ))
}
