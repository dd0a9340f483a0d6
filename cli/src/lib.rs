//! The core's checks for programs in other languages (the `funnel-mrac` binary): the Python plant asks here
//! whether an airframe file can be flown instead of restating the rules of `funnel_mrac::airframe`.
//!
//! A plant may fly a variation of the file the controller was built for (a campaign's heavier vehicle, a failed
//! motor): an [`Override`] sets one number of the document before the core checks it, so the varied airframe is
//! held to the same rules as a file. The controller never sees overrides.
#![forbid(unsafe_code)]

use funnel_mrac::{Airframe, ConfigError};
use serde_json::Value;

/// The override key that is not a field of the file: it multiplies the whole inertia tensor (a campaign axis).
pub const INERTIA_SCALE: &str = "inertia_scale";

/// One plant-only change: `key` is a JSON path of a number in the file (`mass`, `motors[0].efficiency`,
/// `inertia[2][2]`) or [`INERTIA_SCALE`], `value` its new value as text (parsed exactly, as the command line
/// gives it).
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: String,
}

impl Override {
    /// `PATH=VALUE`, as `--set` takes it.
    pub fn parse(arg: &str) -> Option<Self> {
        let (key, value) = arg.split_once('=')?;
        Some(Self {
            key: key.trim().to_string(),
            value: value.trim().to_string(),
        })
    }

    fn refused(&self, why: impl std::fmt::Display) -> ConfigError {
        ConfigError::new(&self.key, format!("cannot be overridden: {why}"))
    }

    fn number(&self) -> Result<f64, ConfigError> {
        match self.value.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(self.refused(format!("the value must be a finite number, got {v}"))),
            Err(_) => Err(self.refused(format!("the value must be a number, got {:?}", self.value))),
        }
    }

    /// Sets the number in `doc` (an airframe document that parsed as JSON).
    pub fn apply(&self, doc: &mut Value) -> Result<(), ConfigError> {
        let value = self.number()?;
        if self.key == INERTIA_SCALE {
            if value <= 0.0 {
                return Err(self.refused(format!("the value must be > 0, got {value}")));
            }
            let rows = doc
                .get_mut("inertia")
                .and_then(Value::as_array_mut)
                .ok_or_else(|| self.refused("the file has no `inertia` matrix to scale"))?;
            for entry in rows
                .iter_mut()
                .flat_map(|row| row.as_array_mut().into_iter().flatten())
            {
                let x = entry
                    .as_f64()
                    .ok_or_else(|| self.refused("`inertia` must hold only numbers to be scaled"))?;
                *entry =
                    finite_number(x * value).ok_or_else(|| self.refused("the scaled inertia overflows"))?;
            }
            return Ok(());
        }
        let target = self.locate(doc)?;
        if !target.is_number() {
            return Err(self.refused("it is not a number field"));
        }
        // A whole number stays one (`spin`): the file's integer fields refuse a float even when it is integral.
        let whole = target.is_i64() && value.fract() == 0.0 && value.abs() < 2f64.powi(53);
        *target = if whole {
            Value::from(value as i64)
        } else {
            finite_number(value).expect("checked finite above")
        };
        Ok(())
    }

    /// The value at `key` (`name`, `name[i]`, joined by `.`; `inertia[0][1]`).
    fn locate<'a>(&self, doc: &'a mut Value) -> Result<&'a mut Value, ConfigError> {
        let example = format!("e.g. mass, {INERTIA_SCALE}, motors[0].efficiency");
        let mut node = doc;
        for part in self.key.split('.') {
            let (name, indices) = split_indices(part)
                .ok_or_else(|| self.refused(format!("`{part}` is not a field name; {example}")))?;
            node = node
                .as_object_mut()
                .and_then(|fields| fields.get_mut(name))
                .ok_or_else(|| self.refused(format!("there is no field `{name}`; {example}")))?;
            for i in indices {
                let entries = node.as_array().map_or(0, Vec::len);
                node = node.get_mut(i).ok_or_else(|| {
                    self.refused(format!(
                        "`{name}` has {entries} entries (0..{})",
                        entries.saturating_sub(1)
                    ))
                })?;
            }
        }
        Ok(node)
    }
}

/// `motors[2]` → ("motors", [2]); `inertia[0][1]` → ("inertia", [0, 1]); None if it is neither a name nor indexed.
fn split_indices(part: &str) -> Option<(&str, Vec<usize>)> {
    let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
        return None;
    }
    let mut indices = Vec::new();
    while !rest.is_empty() {
        let (index, tail) = rest.strip_prefix('[')?.split_once(']')?;
        indices.push(index.parse().ok()?);
        rest = tail;
    }
    Some((name, indices))
}

fn finite_number(x: f64) -> Option<Value> {
    serde_json::Number::from_f64(x).map(Value::Number)
}

/// The airframe of `text` (an airframe file's content) with `overrides` applied in order, checked by the core.
pub fn check_airframe(text: &str, overrides: &[Override]) -> Result<Airframe, ConfigError> {
    if overrides.is_empty() {
        return Airframe::from_json_str(text);
    }
    let mut doc: Value = match serde_json::from_str(text) {
        Ok(doc) => doc,
        // The core says where the text breaks (line, column), in the words it uses for a file.
        Err(e) => {
            return Err(Airframe::from_json_str(text)
                .err()
                .unwrap_or_else(|| ConfigError::new("airframe", format!("invalid JSON: {e}"))))
        }
    };
    for o in overrides {
        o.apply(&mut doc)?;
    }
    Airframe::from_json_value(doc)
}
