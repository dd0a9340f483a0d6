//! A multirotor described as data (`config/airframes/*.json`): what the allocation assumes and what a plant flies.
//!
//! One file serves both sides on purpose: the controller reads the mixer's view of it (`mixer_position`, `spin`,
//! `yaw_torque_coefficient`, the thrust limits, `command_polynomial`), a plant reads the truth (`position`,
//! `reaction_torque_coefficient`, `efficiency`, mass, inertia, drag, offsets). The reference keeps the two views
//! apart (the X8's mixer arms and c_t = 0.01 m are not its physical arms and K_τ/K_ω = 0.0353 m, §14 #16), and so
//! does this file. The controller's m̂, Ĵ are estimates and stay in the gains file (`vehicle`).
use std::path::Path;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::config::{parse_json, parse_value, Check};
use crate::error::ConfigError;
use crate::motors::MAX_MOTORS;
use crate::symmetric::symmetric_positive_definite;

/// The fewest motors that can produce thrust and three independent moments.
pub const MIN_MOTORS: usize = 4;

/// Below this ratio of the smallest to the largest singular value of S the layout counts as unable to produce an
/// independent thrust or moment (a well-built multirotor has ≈ 1).
const MIN_RELATIVE_SINGULAR_VALUE: f64 = 1e-6;

/// Rounding allowance of the triangle inequality J₁ + J₂ ≥ J₃ of the principal moments, relative to J₃: a flat
/// body has J₁ + J₂ = J₃ exactly, which its eigenvalues miss by a few ulps.
const PRINCIPAL_MOMENTS_RTOL: f64 = 1e-9;

const AXES: [&str; 4] = ["thrust", "roll", "pitch", "yaw"];

/// The shipped airframes, by name.
pub const SHIPPED_AIRFRAMES: [(&str, &str); 2] = [
    ("x8", include_str!("../config/airframes/x8.json")),
    ("quad", include_str!("../config/airframes/quad.json")),
];

/// One motor-propeller unit. Thrust acts along −z_body; its yaw torque is τ_z = −spin · coefficient · T.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    pub name: String,
    /// (x, y) from the COM, FRD, m: where the plant applies the thrust.
    pub position: [f64; 2],
    /// (x, y) from the COM, FRD, m: what the allocation assumes.
    pub mixer_position: [f64; 2],
    /// +1 counter-clockwise (seen from above), −1 clockwise.
    pub spin: i32,
    /// Per-motor saturation, N.
    pub thrust_min: f64,
    pub thrust_max: f64,
    /// Plant only (1 = healthy, 0 = failed); the controller never reads it.
    pub efficiency: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Airframe {
    pub name: String,
    pub description: String,
    /// Where the numbers come from.
    pub source: String,
    /// kg (plant truth).
    pub mass: f64,
    /// About the COM, FRD, kg·m², row-major (plant truth).
    pub inertia: [[f64; 3]; 3],
    /// Simulator numbering: the order of the FMU's `motor.*[i]` variables.
    pub motors: Vec<Motor>,
    /// c_t of the mixer, m.
    pub yaw_torque_coefficient: f64,
    /// K_τ/K_ω of the plant, m.
    pub reaction_torque_coefficient: f64,
    /// Thrust (N) → normalized command, highest power first; the result is clamped to [0, 1].
    pub command_polynomial: Vec<f64>,
    /// k_d = ½ρAC_D, kg/m.
    pub drag_coefficient: f64,
    /// NED, m, at rest, level, yaw 0.
    pub initial_marker_position: [f64; 3],
    /// FRD, m, from the COM to the tracking marker whose p, v the controller sees.
    pub marker_offset: [f64; 3],
    /// FRD, m, from the COM to where a slung payload's rope is attached.
    pub rope_attachment_offset: [f64; 3],
}

impl Airframe {
    /// Parses and validates; errors name the JSON path (`motors[2].thrust_max`) and the rule.
    pub fn from_json_str(text: &str) -> Result<Self, ConfigError> {
        let airframe: Self = parse_json(text, "airframe")?;
        airframe.validate()?;
        Ok(airframe)
    }

    /// [`Self::from_json_str`] for a document already read as JSON (a file with a plant's overrides applied):
    /// the same rules, the numbers exactly as in `value`.
    pub fn from_json_value(value: serde_json::Value) -> Result<Self, ConfigError> {
        let airframe: Self = parse_value(value, "airframe")?;
        airframe.validate()?;
        Ok(airframe)
    }

    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new(
                path.display().to_string(),
                format!("cannot read the airframe file: {e}"),
            )
        })?;
        Self::from_json_str(&text)
            .map_err(|e| ConfigError::new(format!("{}: {}", path.display(), e.field), e.rule))
    }

    /// A shipped airframe (`x8`, `quad`).
    pub fn shipped(name: &str) -> Result<Self, ConfigError> {
        let (_, text) = SHIPPED_AIRFRAMES
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| {
                let names: Vec<_> = SHIPPED_AIRFRAMES.iter().map(|(n, _)| *n).collect();
                ConfigError::new(
                    "airframe",
                    format!("no shipped airframe `{name}`; choose one of {names:?} or load a file"),
                )
            })?;
        Self::from_json_str(text)
    }

    /// The paper's X8.
    pub fn x8() -> Self {
        Self::shipped("x8").expect("the shipped X8 airframe is valid")
    }

    pub fn motor_count(&self) -> usize {
        self.motors.len()
    }

    /// Every rule, including that both layouts, the mixer's and the plant's, can produce thrust and three
    /// independent moments.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_fields()?;
        for layout in [Layout::Mixer, Layout::Plant] {
            let (s, _) = self.scaled(layout)?;
            check_rank(&s, layout)?;
        }
        Ok(())
    }

    /// Columns of the effectiveness matrix B (4 × n, thrusts → [u1, u2, u3, u4]) the allocation assumes:
    /// (1, −y_i, x_i, −σ_i c_t) for `mixer_position` (x_i, y_i), spin σ_i and c_t = `yaw_torque_coefficient`.
    pub fn effectiveness_columns(&self) -> Vec<[f64; 4]> {
        self.columns(Layout::Mixer)
    }

    /// The same matrix for what the thrusts do to the vehicle: the physical `position`s and
    /// `reaction_torque_coefficient` K_τ/K_ω (thrust T_i at (x_i, y_i) along −z_body gives the moment (−y_i T_i,
    /// x_i T_i, 0) about the COM, whatever its height).
    pub fn vehicle_effectiveness_columns(&self) -> Vec<[f64; 4]> {
        self.columns(Layout::Plant)
    }

    /// The effectiveness matrix B as D·S with D = diag(row maxima), so that S's rows have comparable size.
    /// Returns (S, D).
    pub fn scaled_effectiveness(&self) -> Result<(DMatrix<f64>, [f64; 4]), ConfigError> {
        self.scaled(Layout::Mixer)
    }

    fn columns(&self, layout: Layout) -> Vec<[f64; 4]> {
        let c = layout.yaw_coefficient(self);
        self.motors
            .iter()
            .map(|m| {
                let [x, y] = layout.position(m);
                [1.0, -y, x, -f64::from(m.spin) * c]
            })
            .collect()
    }

    fn scaled(&self, layout: Layout) -> Result<(DMatrix<f64>, [f64; 4]), ConfigError> {
        let columns = self.columns(layout);
        let mut row_scale = [0.0; 4];
        for (k, scale) in row_scale.iter_mut().enumerate() {
            *scale = columns.iter().fold(0.0f64, |acc, c| acc.max(c[k].abs()));
            if !(*scale > 0.0 && scale.is_finite()) {
                return Err(singular(layout, k, "every motor contributes 0"));
            }
        }
        let s = DMatrix::from_fn(4, columns.len(), |k, i| columns[i][k] / row_scale[k]);
        Ok((s, row_scale))
    }

    fn check_fields(&self) -> Result<(), ConfigError> {
        let word = |c: char| c.is_ascii_alphanumeric() || c == '-' || c == '_';
        if self.name.is_empty() || !self.name.chars().all(word) {
            return Err(ConfigError::new(
                "name",
                format!(
                    "must be a word of letters, digits, - or _ (it names the FMU and the results directory), got {:?}",
                    self.name
                ),
            ));
        }
        Check::positive("mass", self.mass)?;
        let inertia = DMatrix::from_fn(3, 3, |i, j| self.inertia[i][j]);
        symmetric_positive_definite("inertia", &inertia, false)?;
        // A rigid body's principal moments obey J₁ + J₂ ≥ J₃ (each is a sum of two of the three second moments of
        // its mass): a tensor that breaks it is a typo, not a vehicle, and the plant would fly it regardless.
        let mut moments: Vec<f64> = inertia.symmetric_eigen().eigenvalues.iter().copied().collect();
        moments.sort_by(f64::total_cmp);
        if moments[0] + moments[1] < moments[2] * (1.0 - PRINCIPAL_MOMENTS_RTOL) {
            return Err(ConfigError::new(
                "inertia",
                format!(
                    "must satisfy the triangle inequality of principal moments (J1 + J2 >= J3), got {moments:?}"
                ),
            ));
        }
        let n = self.motors.len();
        if !(MIN_MOTORS..=MAX_MOTORS).contains(&n) {
            return Err(ConfigError::new(
                "motors",
                format!("must list {MIN_MOTORS} to {MAX_MOTORS} motors, got {n}"),
            ));
        }
        for (i, m) in self.motors.iter().enumerate() {
            let field = |name: &str| format!("motors[{i}].{name}");
            Check::all_finite(&field("position"), &m.position)?;
            Check::all_finite(&field("mixer_position"), &m.mixer_position)?;
            if m.spin != 1 && m.spin != -1 {
                return Err(ConfigError::new(
                    field("spin"),
                    format!("must be +1 (counter-clockwise) or -1 (clockwise), got {}", m.spin),
                ));
            }
            Check::non_negative(&field("thrust_min"), m.thrust_min)?;
            Check::finite(&field("thrust_max"), m.thrust_max)?;
            Check::greater(&field("thrust_max"), m.thrust_max, "thrust_min", m.thrust_min)?;
            Check::non_negative(&field("efficiency"), m.efficiency)?;
            if m.efficiency > 1.0 {
                return Err(ConfigError::new(
                    field("efficiency"),
                    format!("must be within [0, 1] (1 = healthy), got {}", m.efficiency),
                ));
            }
        }
        Check::positive("yaw_torque_coefficient", self.yaw_torque_coefficient)?;
        Check::positive("reaction_torque_coefficient", self.reaction_torque_coefficient)?;
        if self.command_polynomial.is_empty() {
            return Err(ConfigError::new(
                "command_polynomial",
                "must hold at least one coefficient (highest power first)",
            ));
        }
        Check::all_finite("command_polynomial", &self.command_polynomial)?;
        Check::non_negative("drag_coefficient", self.drag_coefficient)?;
        for (name, v) in [
            ("initial_marker_position", &self.initial_marker_position),
            ("marker_offset", &self.marker_offset),
            ("rope_attachment_offset", &self.rope_attachment_offset),
        ] {
            Check::all_finite(name, v)?;
        }
        Ok(())
    }
}

/// The two views of where the motors push (module doc): the mixer's, which the allocation inverts, and the plant's,
/// which it flies. Each must produce thrust and three independent moments.
#[derive(Debug, Clone, Copy)]
enum Layout {
    Mixer,
    Plant,
}

impl Layout {
    fn position(self, m: &Motor) -> [f64; 2] {
        match self {
            Self::Mixer => m.mixer_position,
            Self::Plant => m.position,
        }
    }

    fn yaw_coefficient(self, airframe: &Airframe) -> f64 {
        match self {
            Self::Mixer => airframe.yaw_torque_coefficient,
            Self::Plant => airframe.reaction_torque_coefficient,
        }
    }

    /// What its message calls it and the fields that make each axis's row (none for thrust, which is 1 per motor).
    fn names(self) -> (&'static str, [&'static str; 4]) {
        match self {
            Self::Mixer => (
                "the layout",
                [
                    "",
                    "motors[].mixer_position[1] (y)",
                    "motors[].mixer_position[0] (x)",
                    "motors[].spin",
                ],
            ),
            Self::Plant => (
                "the plant's layout (motors[].position, reaction_torque_coefficient)",
                [
                    "",
                    "motors[].position[1] (y)",
                    "motors[].position[0] (x)",
                    "motors[].spin",
                ],
            ),
        }
    }
}

fn singular(layout: Layout, axis: usize, why: &str) -> ConfigError {
    let (what, fields) = layout.names();
    let hint = match fields[axis] {
        "" => String::new(),
        f => format!("; check {f}"),
    };
    ConfigError::new(
        "motors",
        format!(
            "{what} cannot produce an independent {} {}: {why}{hint}",
            AXES[axis],
            if axis == 0 { "force" } else { "moment" }
        ),
    )
}

/// Full row rank of S; if not, names the moment whose row lies (nearly) in the span of the others.
fn check_rank(s: &DMatrix<f64>, layout: Layout) -> Result<(), ConfigError> {
    let sv = s.clone().svd(false, false).singular_values;
    let (largest, smallest) = (sv.max(), sv.min());
    if smallest > MIN_RELATIVE_SINGULAR_VALUE * largest {
        return Ok(());
    }
    let independence = |k: usize| {
        let others = s.clone().remove_row(k);
        let row = s.row(k).transpose();
        let projected = match others.clone().pseudo_inverse(1e-12) {
            Ok(p) => p * (&others * &row),
            Err(_) => row.clone(),
        };
        (&row - projected).norm() / row.norm()
    };
    let axis = (1..4)
        .min_by(|a, b| independence(*a).total_cmp(&independence(*b)))
        .unwrap_or(3);
    Err(singular(
        layout,
        axis,
        &format!(
            "the effectiveness matrix has relative singular value {:.1e}",
            smallest / largest
        ),
    ))
}
