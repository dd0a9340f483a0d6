//! Gains, vehicle and funnel parameters as loaded from JSON, and their validation.
//!
//! The JSON layout mirrors the reference simulator's X8 gain file (reference document §3–§9); each field's
//! doc comment names the symbol it holds. Files are strict (`deny_unknown_fields`) so that a typo is an error,
//! not a silently ignored gain.
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::yaw::YawReference;

/// Which control law the pipeline runs in its outer loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// Theorem IV.1: robust MRAC with the funnel constraint H(t, e) > 0.
    Funnel,
    /// The classical counterpart: the same law with H ≡ 1, M = 0 and no η.
    Classical,
    /// The same pipeline with adaptation off (K̂ ≡ 0 in both loops): the PID-like controller.
    Baseline,
}

impl ControllerKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Funnel => "funnel",
            Self::Classical => "classical",
            Self::Baseline => "baseline",
        }
    }
}

/// Which form of λ_sat (eq. 13) the η law uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LambdaSatForm {
    /// The reference simulator's form: λmin of the combined matrix, clamped at 0 (default).
    Eigenvalue,
    /// The paper's eq. (13), built from separate eigenvalue bounds; more conservative.
    Conservative,
}

/// Vehicle data the controller assumes (not the plant's truth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// m̂, kg.
    pub mass: f64,
    /// Î about the COM in FRD axes, kg·m², row-major.
    pub inertia: [[f64; 3]; 3],
    /// g, m/s², along +z NED.
    pub gravity: f64,
}

/// Ramp dead zone μ(‖e‖) of eq. (21): 0 below E0, 1 above E1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadZoneConfig {
    pub e0: f64,
    pub e1: f64,
}

/// Ellipsoidal projection sets of the three adaptive blocks (semi-axes a and the inner ratio α).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectionConfig {
    pub alpha: f64,
    pub semi_axis_kx: f64,
    pub semi_axis_kr: f64,
    pub semi_axis_theta: f64,
}

/// Optional e-modification (off in the paper's runs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EModificationConfig {
    pub enabled: bool,
    /// σ, the leakage gain multiplying ‖g‖K̂.
    pub sigma: f64,
}

/// Outer (translational) MRAC loop, reference §5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OuterLoopConfig {
    /// K_P of the reference model and the baseline PD (diagonal).
    pub k_p: [f64; 3],
    /// K_D (diagonal).
    pub k_d: [f64; 3],
    /// K_I of the reference command's integral state (diagonal).
    pub k_i: [f64; 3],
    /// Q of eq. (14), 6×6 row-major.
    pub q: [[f64; 6]; 6],
    /// Γ_x (diagonal, 6).
    pub gamma_x: [f64; 6],
    /// Γ_r (diagonal, 3).
    pub gamma_r: [f64; 3],
    /// Γ_Θ (diagonal, 6).
    pub gamma_theta: [f64; 6],
    pub dead_zone: DeadZoneConfig,
    pub projection: ProjectionConfig,
    pub e_modification: EModificationConfig,
}

/// Outer-loop safety mechanism, reference §7.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    pub enabled: bool,
    /// T_max of the thrust sphere, N.
    pub thrust_max: f64,
    /// θ_max, degrees.
    pub max_pitch_deg: f64,
    /// φ_max, degrees.
    pub max_roll_deg: f64,
    /// α_plane of the no-free-fall plane μ_z ≤ α_plane m̂ g.
    pub alpha_plane: f64,
    /// ε, N: a constraint whose denominator is below ε, or a μ_raw shorter than ε, is skipped.
    pub epsilon: f64,
}

/// The two identical 2nd-order differentiators of φ_ref and θ_ref: ω_n² s/(s² + 2ζω_n s + ω_n²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DifferentiatorConfig {
    pub natural_frequency: f64,
    pub damping_ratio: f64,
}

/// Inner (rotational) loop, reference §8: angle PI, rate reference model, rate MRAC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InnerLoopConfig {
    pub k_p_angle: [f64; 3],
    pub k_i_angle: [f64; 3],
    pub k_p_rate: [f64; 3],
    pub k_i_rate: [f64; 3],
    pub k_p_rate_ref: [f64; 3],
    pub k_i_rate_ref: [f64; 3],
    /// Q_rot (diagonal).
    pub q: [f64; 3],
    pub gamma_x: [f64; 3],
    pub gamma_r: [f64; 3],
    pub gamma_theta: [f64; 6],
    pub dead_zone: DeadZoneConfig,
    pub projection: ProjectionConfig,
    pub e_modification: EModificationConfig,
}

/// Funnel parameters, reference §6 and paper eqs. (9)–(18).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FunnelConfig {
    pub eta_max: f64,
    pub delta1: f64,
    pub delta2: f64,
    pub delta3: f64,
    /// Initial diameter η_max − η(t0)², which sets η(t0).
    pub diameter0: f64,
    /// e_min; `null` computes it from eq. (11).
    pub e_min: Option<f64>,
    /// ξ̄_d, the bound on the unmatched uncertainty.
    pub xi_bar_d: f64,
    /// ν of eq. (13).
    pub nu: f64,
    /// u_max, u_min, Δu_min of eq. (18), N.
    pub u_max: f64,
    pub u_min: f64,
    pub du_min: f64,
    /// Q_M of eq. (10), 6×6 row-major.
    pub q_m: [[f64; 6]; 6],
    pub lambda_sat_form: LambdaSatForm,
}

/// Everything the controller needs besides the airframe ([`crate::Airframe`]), as one JSON file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    pub controller: ControllerKind,
    pub vehicle: VehicleConfig,
    pub outer: OuterLoopConfig,
    pub safety: SafetyConfig,
    pub differentiator: DifferentiatorConfig,
    pub inner: InnerLoopConfig,
    /// Required for `funnel`; ignored by `classical` and `baseline`.
    pub funnel: Option<FunnelConfig>,
    /// `smooth` (default when absent) or `tangent_step`, see [`crate::yaw`].
    #[serde(default)]
    pub yaw_reference: YawReference,
}

/// The default gain files shipped with the crate (and in the FMU's resources), per shipped airframe.
pub const DEFAULT_FUNNEL_GAINS: &str = include_str!("../config/gains/funnel.json");
pub const DEFAULT_CLASSICAL_GAINS: &str = include_str!("../config/gains/classical.json");
const SHIPPED_GAINS: [(&str, &str, &str); 2] = [
    ("x8", DEFAULT_FUNNEL_GAINS, DEFAULT_CLASSICAL_GAINS),
    (
        "quad",
        include_str!("../config/gains/quad/funnel.json"),
        include_str!("../config/gains/quad/classical.json"),
    ),
];

impl Gains {
    /// The reference X8 gains for the given law (baseline uses the classical file with adaptation off).
    pub fn reference(kind: ControllerKind) -> Self {
        Self::shipped("x8", kind).expect("the shipped gain files are valid")
    }

    /// The shipped gains of a shipped airframe (`x8`, `quad`) for the given law.
    pub fn shipped(airframe: &str, kind: ControllerKind) -> Result<Self, ConfigError> {
        let (_, funnel, classical) = SHIPPED_GAINS
            .iter()
            .find(|(name, _, _)| *name == airframe)
            .ok_or_else(|| {
                ConfigError::new("airframe", format!("no shipped gains for airframe `{airframe}`"))
            })?;
        let text = match kind {
            ControllerKind::Funnel => funnel,
            ControllerKind::Classical | ControllerKind::Baseline => classical,
        };
        let mut gains = Self::from_json_str(text)?;
        gains.controller = kind;
        Ok(gains)
    }

    /// Valid JSON of the wrong shape is reported at its JSON path (`funnel.eta_max`: expected a number,
    /// found the string "0.3"); broken JSON at its line and column.
    pub fn from_json_str(text: &str) -> Result<Self, ConfigError> {
        parse_json(text, "gains").map_err(|e| {
            // Gains files written before the airframe file carried the X8 mixer; say where it went.
            let old_mixer = serde_json::from_str::<serde_json::Value>(text)
                .is_ok_and(|v| v.get("mixer").is_some());
            if old_mixer {
                ConfigError::new(
                    "mixer",
                    "the mixer moved to the airframe file (config/airframes/*.json: motors[].mixer_position, \
                     motors[].spin, motors[].thrust_min/thrust_max, yaw_torque_coefficient); delete the `mixer` \
                     section from the gains file",
                )
            } else {
                e
            }
        })
    }

    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new(
                path.display().to_string(),
                format!("cannot read the gains file: {e}"),
            )
        })?;
        Self::from_json_str(&text)
            .map_err(|e| ConfigError::new(format!("{}: {}", path.display(), e.field), e.rule))
    }
}

/// Deserializes `text`, reporting a value of the wrong shape at its JSON path and broken JSON (or JSON that is
/// not an object, `what`) at its line and column.
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> Result<T, ConfigError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let syntax_at = |field: &str, e: &serde_json::Error| {
        ConfigError::new(
            field,
            format!("invalid JSON at line {}, column {}: {e}", e.line(), e.column()),
        )
    };
    let syntax = |e: &serde_json::Error| syntax_at(what, e);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let (path, inner) = (e.path().to_string(), e.inner());
        if let Some(missing) = missing_field(&path, inner, what) {
            return missing;
        }
        if path == "." {
            return syntax(inner);
        }
        // Inside a value (`funnel.eta_max`: 1e400 out of range, an array with too many entries, a file
        // cut short): the path says which setting, line and column where.
        if !inner.is_data() {
            // `?` is a key not read yet (the file ends or breaks before it): name the section around it.
            let known = path.trim_end_matches('?').trim_end_matches('.');
            return syntax_at(if known.is_empty() { what } else { known }, inner);
        }
        ConfigError::new(
            path,
            format!(
                "{} (line {}, column {})",
                json_rule(inner),
                inner.line(),
                inner.column()
            ),
        )
    })?;
    de.end().map_err(|e| syntax(&e))?;
    Ok(value)
}

/// Deserializes a document already read as JSON (an airframe file with a plant's overrides applied): a value of
/// the wrong shape is reported at its JSON path as by [`parse_json`], without a line and column (there is no text).
pub(crate) fn parse_value<T: serde::de::DeserializeOwned>(
    value: serde_json::Value,
    what: &str,
) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let (path, inner) = (e.path().to_string(), e.inner());
        missing_field(&path, inner, what).unwrap_or_else(|| {
            let field = if path == "." { what.to_string() } else { path };
            ConfigError::new(field, json_rule(inner))
        })
    })
}

/// serde's "missing field `x`" at `path` as the error of the field `path.x`.
fn missing_field(path: &str, inner: &serde_json::Error, what: &str) -> Option<ConfigError> {
    let text = inner.to_string();
    let name = text
        .strip_prefix("missing field `")
        .and_then(|t| t.split('`').next())?;
    let field = if path == "." {
        name.to_string()
    } else {
        format!("{path}.{name}")
    };
    Some(ConfigError::new(
        field,
        format!("is missing from the {what} file"),
    ))
}

/// serde's "invalid type: string \"0.3\", expected f64" as "expected a number, found the string \"0.3\"".
fn json_rule(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let text = text.split(" at line ").next().unwrap_or(&text);
    let Some((found, expected)) = text
        .strip_prefix("invalid type: ")
        .and_then(|t| t.split_once(", expected "))
    else {
        return text.to_string();
    };
    let expected = match expected {
        "f64" | "f32" => "a number",
        "usize" | "u64" | "u32" | "i64" | "i32" => "a whole number",
        "a boolean" | "bool" => "true or false",
        other => other,
    };
    let found = match found {
        "map" => "an object".to_string(),
        "sequence" => "an array".to_string(),
        "null" => "null".to_string(),
        other if other.starts_with("string ") => format!("the {other}"),
        other => other.to_string(),
    };
    format!("expected {expected}, found {found}")
}

/// Checks shared by every validator: a finite number within an open or closed range.
pub(crate) struct Check;

impl Check {
    pub(crate) fn finite(field: &str, value: f64) -> Result<f64, ConfigError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(ConfigError::new(
                field,
                format!("must be a finite number, got {value}"),
            ))
        }
    }

    pub(crate) fn positive(field: &str, value: f64) -> Result<f64, ConfigError> {
        Self::finite(field, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(ConfigError::new(field, format!("must be > 0, got {value}")))
        }
    }

    pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, ConfigError> {
        Self::finite(field, value)?;
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(ConfigError::new(field, format!("must be >= 0, got {value}")))
        }
    }

    pub(crate) fn all_finite(field: &str, values: &[f64]) -> Result<(), ConfigError> {
        for (i, v) in values.iter().enumerate() {
            Self::finite(&format!("{field}[{i}]"), *v)?;
        }
        Ok(())
    }

    pub(crate) fn all_positive(field: &str, values: &[f64]) -> Result<(), ConfigError> {
        for (i, v) in values.iter().enumerate() {
            Self::positive(&format!("{field}[{i}]"), *v)?;
        }
        Ok(())
    }

    pub(crate) fn greater(field: &str, value: f64, other_name: &str, other: f64) -> Result<(), ConfigError> {
        if value > other {
            Ok(())
        } else {
            Err(ConfigError::new(
                field,
                format!("must be > {other_name} ({other}), got {value}"),
            ))
        }
    }
}
