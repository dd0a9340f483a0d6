//! Errors reported to users of the controller core.
use std::fmt;

/// A configuration value (gains, vehicle or mission) that breaks one of the rules the controller needs.
///
/// `field` is the dotted path of the offending value in the JSON file (for example `funnel.delta3`),
/// `rule` says what was expected and what was found.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub field: String,
    pub rule: String,
}

impl ConfigError {
    pub fn new(field: impl Into<String>, rule: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            rule: rule.into(),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.field, self.rule)
    }
}

impl std::error::Error for ConfigError {}

/// A controller state (e.g. one restored from a saved FMU state) that breaks an invariant the controller
/// relies on: `quantity` is its path in the state (for example `outer.gains.kx` or `eta`), `rule` what was
/// expected and what was found.
#[derive(Debug, Clone, PartialEq)]
pub struct InvalidState {
    pub quantity: String,
    pub rule: String,
}

impl InvalidState {
    pub fn new(quantity: impl Into<String>, rule: impl Into<String>) -> Self {
        Self {
            quantity: quantity.into(),
            rule: rule.into(),
        }
    }

    /// Every value of `quantity` finite; the error names the first one that is not.
    pub fn finite(quantity: &str, values: &[f64]) -> Result<(), Self> {
        match values.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) if values.len() == 1 => {
                Err(Self::new(quantity, format!("must be finite, got {}", values[i])))
            }
            Some(i) => Err(Self::new(
                quantity,
                format!("must be finite, entry {i} is {}", values[i]),
            )),
        }
    }
}

impl fmt::Display for InvalidState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.quantity, self.rule)
    }
}

impl std::error::Error for InvalidState {}
