//! fmi2Status, the failure a call returns, and the logger with the categories the master enabled.
use strum::VariantArray;

use crate::vocabulary::LogCategory;

/// fmi2Status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// Why a call failed: the status to return and the message to log (under logStatusError/logStatusFatal).
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            status: Status::Error,
            message: message.into(),
        }
    }
}

pub type FmiResult<T = Status> = Result<T, Failure>;

/// `fail!("…", args)`: an fmi2Error [`Failure`] with the formatted message.
macro_rules! fail {
    ($($message:tt)*) => {
        $crate::logging::Failure::error(format!($($message)*))
    };
}

/// `bail!("…", args)`: returns the fmi2Error [`Failure`] with the formatted message.
macro_rules! bail {
    ($($message:tt)*) => {
        return Err($crate::logging::fail!($($message)*))
    };
}

pub(crate) use {bail, fail};

/// Where log messages go. The FFI layer wraps the master's callback; tests capture into a vector.
pub trait LogSink: Send {
    fn log(&self, status: Status, category: LogCategory, message: &str);
    /// Delivers what `log` queued; a sink that delivers at once has nothing to do.
    fn flush(&self) {}
}

/// The logger plus the categories the master enabled.
pub struct Logger {
    sink: Option<Box<dyn LogSink>>,
    enabled: [bool; LogCategory::VARIANTS.len()],
}

impl Logger {
    pub fn new(sink: Option<Box<dyn LogSink>>, logging_on: bool) -> Self {
        Self {
            sink,
            enabled: [logging_on; LogCategory::VARIANTS.len()],
        }
    }

    /// Errors and fatal errors always reach the master (it must learn why a call failed); warnings and
    /// events only when their category is enabled.
    pub fn log(&self, status: Status, category: LogCategory, message: &str) {
        let always = matches!(category, LogCategory::StatusError | LogCategory::StatusFatal);
        if let (true, Some(sink)) = (always || self.enabled[category as usize], &self.sink) {
            sink.log(status, category, message);
        }
    }

    /// What the sink queued during the call, for the host once the call is past its panic barrier (`abi.rs`).
    pub fn flush(&self) {
        if let Some(sink) = &self.sink {
            sink.flush();
        }
    }

    pub fn event(&self, message: &str) {
        self.log(Status::Ok, LogCategory::Events, message);
    }

    pub fn warning(&self, message: &str) {
        self.log(Status::Warning, LogCategory::StatusWarning, message);
    }

    /// The reason a call returns fmi2Warning. FMI 2.0.5 §2.1.3 says the logger was called for it, so, like
    /// an error, it reaches the master whatever loggingOn and the categories say.
    pub fn status_warning(&self, message: &str) {
        if let Some(sink) = &self.sink {
            sink.log(Status::Warning, LogCategory::StatusWarning, message);
        }
    }

    /// fmi2SetDebugLogging (FMI 2.0.5 §2.1.5): no categories switches all of them; `on` with categories
    /// outputs *only* those; `off` with categories stops those and keeps the rest. `logAll` names every
    /// category.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> FmiResult {
        if categories.is_empty() {
            self.enabled = [on; LogCategory::VARIANTS.len()];
            return Ok(Status::Ok);
        }
        let mut named = [false; LogCategory::VARIANTS.len()];
        for name in categories {
            match name.parse::<LogCategory>().ok() {
                Some(LogCategory::All) => named = [true; LogCategory::VARIANTS.len()],
                Some(c) => named[c as usize] = true,
                None => {
                    let known: Vec<&str> = LogCategory::VARIANTS.iter().map(|c| c.into()).collect();
                    bail!(
                        "fmi2SetDebugLogging: unknown log category \"{name}\"; the declared categories are {}",
                        known.join(", ")
                    );
                }
            }
        }
        for (enabled, named) in self.enabled.iter_mut().zip(named) {
            if on {
                *enabled = named;
            } else if named {
                *enabled = false;
            }
        }
        Ok(Status::Ok)
    }
}
