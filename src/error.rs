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
