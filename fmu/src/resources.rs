//! Where the configuration comes from: `fmuResourceLocation`, the gains and mission files, their loading,
//! and the translation of the core's errors into the FMU's parameter and variable names.
use std::path::{Path, PathBuf};

use funnel_mrac::{Airframe, ConfigError, ControllerKind, Gains, Mission, StepError};
use strum::VariantArray;

use crate::logging::{fail, Failure, FmiResult, Logger};
use crate::values::Parameters;
use crate::vars::GainParameter;

/// Default files inside `resources/`.
pub fn default_gains_resource(kind: ControllerKind) -> String {
    format!("gains/{}.json", kind.name())
}
pub const DEFAULT_MISSION_RESOURCE: &str = "missions/lemniscate.json";

/// The instance's resources directory and the file lookups relative to it.
pub struct Resources {
    pub dir: Option<PathBuf>,
    /// The fmuResourceLocation as given (for messages when it named no local folder).
    pub location: Option<String>,
}

/// Why `path` is not a readable file: missing, a directory, a symbolic-link loop (the OS error says so), ….
fn not_a_file(path: &Path) -> String {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => format!("{} is a directory, not a file", path.display()),
        Ok(_) => format!("{} is not a regular file", path.display()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => format!("no such file {}", path.display()),
        Err(e) => format!("{} cannot be opened: {e}", path.display()),
    }
}

impl Resources {
    /// A file parameter's value as a path: absolute, or relative to the working directory, then to
    /// resources/.
    fn resolve(&self, parameter: &str, value: &str) -> FmiResult<PathBuf> {
        let path = match value.strip_prefix("file:") {
            Some(_) => crate::uri::file_uri_to_path(value).ok_or_else(|| {
                fail!(
                    "parameter {parameter} = \"{value}\" is not a valid file URI; give a path or file:///absolute/path"
                )
            })?,
            None => PathBuf::from(value),
        };
        if path.is_absolute() {
            return if path.is_file() {
                Ok(path)
            } else {
                Err(fail!(
                    "parameter {parameter} = \"{value}\": {}",
                    not_a_file(&path)
                ))
            };
        }
        let bases = std::env::current_dir().ok().into_iter().chain(self.dir.clone());
        let mut tried = Vec::new();
        for candidate in bases.map(|base| base.join(&path)) {
            if candidate.is_file() {
                return Ok(candidate);
            }
            tried.push(not_a_file(&candidate));
        }
        Err(fail!(
            "parameter {parameter} = \"{value}\": not found ({}); give an absolute path",
            tried.join(" and ")
        ))
    }

    /// A default file from resources/, or `None` (with a warning) when the master gave no usable resource
    /// location; the caller then uses the copy compiled into the library, which is the same file.
    fn default_file(&self, relative: &str, logger: &Logger) -> Option<PathBuf> {
        let path = self.dir.as_ref().map(|r| r.join(relative));
        match path {
            Some(p) if p.is_file() => Some(p),
            other => {
                let where_ = match (other, &self.location) {
                    (Some(p), _) => not_a_file(&p),
                    (None, Some(uri)) => format!("fmuResourceLocation \"{uri}\" is not a local file URI"),
                    (None, None) => "no fmuResourceLocation was given".to_string(),
                };
                logger.warning(&format!(
                    "default resource {relative}: {where_}; using the copy built into the library"
                ));
                None
            }
        }
    }

    /// The file a file parameter names; when it is empty, the default resource (`None`: the built-in copy).
    fn file(
        &self,
        parameter: &str,
        value: &str,
        default: &str,
        logger: &Logger,
    ) -> FmiResult<Option<PathBuf>> {
        match value {
            "" => Ok(self.default_file(default, logger)),
            _ => self.resolve(parameter, value).map(Some),
        }
    }

    /// The gains for `kind` and a description of where they came from (for messages).
    pub fn load_gains(
        &self,
        p: &Parameters,
        kind: ControllerKind,
        logger: &Logger,
    ) -> FmiResult<(Gains, String)> {
        let Some(path) = self.file("gains_file", &p.gains_file, &default_gains_resource(kind), logger)?
        else {
            return Ok((
                crate::airframe::default_gains(kind),
                "the built-in default gains".to_string(),
            ));
        };
        let invalid = |field: &str, rule: &str| {
            fail!(
                "gains file {} (parameter gains_file) is invalid: `{field}`: {rule}",
                path.display()
            )
        };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            invalid(
                &path.display().to_string(),
                &format!("cannot read the gains file: {e}"),
            )
        })?;
        let gains = Gains::from_json_str(&text).map_err(|e| invalid(&e.field, &e.rule))?;
        Ok((gains, path.display().to_string()))
    }

    /// `resources/airframe.json` (the built-in copy without a usable resource location), checked against the
    /// interface's motor count.
    pub fn load_airframe(&self, logger: &Logger) -> FmiResult<Airframe> {
        let path = self.default_file(crate::airframe::RESOURCE, logger);
        let source = path
            .as_ref()
            .map_or("the built-in airframe".to_string(), |p| p.display().to_string());
        let airframe = match &path {
            Some(path) => Airframe::from_file(path),
            None => crate::airframe::embedded(),
        };
        airframe
            .and_then(|a| crate::airframe::check_motor_count(&a).map(|()| a))
            .map_err(|e| fail!("airframe file {source} is invalid: `{}`: {}", e.field, e.rule))
    }

    pub fn load_mission(&self, p: &Parameters, logger: &Logger) -> FmiResult<Mission> {
        let Some(path) = self.file("mission_file", &p.mission_file, DEFAULT_MISSION_RESOURCE, logger)? else {
            return Ok(
                Mission::from_json_str(funnel_mrac::DEFAULT_MISSION).expect("the built-in mission is valid")
            );
        };
        Mission::from_file(&path).map_err(|e| {
            fail!(
                "mission file {} (parameter mission_file) is invalid: `{}`: {}",
                path.display(),
                e.field,
                e.rule
            )
        })
    }
}

/// Explains a validation failure in terms of the FMU's parameters: the core's field path is a gain
/// parameter's name when one stands for it.
pub fn config_failure(p: &Parameters, e: &ConfigError, gains_source: &str) -> Failure {
    let gain = |g: GainParameter| p.gains[g as usize];
    let set: Vec<String> = GainParameter::VARIANTS
        .iter()
        .copied()
        .filter(|g| gain(*g).set_by_master)
        .map(|g| format!("{g} = {}", gain(g).value))
        .collect();
    let set_note = if set.is_empty() {
        String::new()
    } else {
        format!(" (parameters set by the master: {})", set.join(", "))
    };
    let rule = &e.rule;
    let message = match e.field.parse::<GainParameter>().ok() {
        Some(g) if gain(g).set_by_master => format!(
            "fmi2ExitInitializationMode: parameter {g} = {} is invalid: {rule}{set_note}; set a valid value before fmi2ExitInitializationMode",
            gain(g).value
        ),
        Some(g) => format!(
            "fmi2ExitInitializationMode: {g} from {gains_source} is invalid: {rule}{set_note}; fix the file or set the parameter {g}"
        ),
        None => format!(
            "fmi2ExitInitializationMode: `{}` from {gains_source} is invalid: {rule}{set_note}",
            e.field
        ),
    };
    Failure::error(message)
}

/// The core's measurement and reference fields and the inputs that feed them.
const INPUT_OF_FIELD: &[(&str, &str)] = &[
    ("position", "pos.*"),
    ("velocity", "vel.*"),
    ("quaternion", "quat.*"),
    ("omega", "omega.*"),
    ("reference.position", "cmd.pos.*"),
    ("reference.velocity", "cmd.vel.*"),
    ("reference.acceleration", "cmd.acc.*"),
    ("reference.yaw", "cmd.yaw"),
];

/// A refused tick, in terms of the inputs.
pub fn step_failure(function: &str, e: &StepError) -> Failure {
    let what = match e {
        StepError::NonFinite { field, value } => {
            let input = INPUT_OF_FIELD
                .iter()
                .find(|(f, _)| f == field)
                .map_or(*field, |(_, i)| i);
            format!("input {input} is not finite ({value})")
        }
        StepError::BadQuaternion { norm } => format!(
            "inputs quat.w/x/y/z have norm {norm}; set a unit quaternion (w, x, y, z), body FRD → NED"
        ),
        other => other.to_string(),
    };
    fail!("{function}: {what}")
}
