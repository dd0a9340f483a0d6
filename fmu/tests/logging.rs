//! The logger: which categories reach the master after fmi2SetDebugLogging.
use std::sync::{Arc, Mutex};

use FunnelMRAC::logging::{LogSink, Logger, Status};
use FunnelMRAC::vars::LogCategory;

struct Capture(Arc<Mutex<Vec<LogCategory>>>);

impl LogSink for Capture {
    fn log(&self, _status: Status, category: LogCategory, _message: &str) {
        self.0.lock().unwrap().push(category);
    }
}

/// Which categories get through after `set_debug_logging(on, names)` on a logger created with
/// `logging_on`, when one message of every category is logged.
fn passed(logging_on: bool, on: bool, names: &[&str]) -> Vec<LogCategory> {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let mut logger = Logger::new(Some(Box::new(Capture(seen.clone()))), logging_on);
    logger.set_debug_logging(on, names).unwrap();
    for c in [
        LogCategory::Events,
        LogCategory::StatusWarning,
        LogCategory::StatusError,
        LogCategory::StatusFatal,
    ] {
        logger.log(Status::Ok, c, "m");
    }
    let out = seen.lock().unwrap().clone();
    out
}

#[test]
fn set_debug_logging_follows_fmi_2_0_5_section_2_1_5() {
    use LogCategory::*;
    assert_eq!(
        passed(true, true, &[]),
        [Events, StatusWarning, StatusError, StatusFatal]
    );
    assert_eq!(
        passed(true, false, &[]),
        [StatusError, StatusFatal],
        "errors always pass"
    );
    assert_eq!(
        passed(true, true, &["logEvents"]),
        [Events, StatusError, StatusFatal]
    );
    assert_eq!(
        passed(false, true, &["logStatusWarning"]),
        [StatusWarning, StatusError, StatusFatal]
    );
    assert_eq!(
        passed(true, false, &["logEvents"]),
        [StatusWarning, StatusError, StatusFatal]
    );
    assert_eq!(
        passed(false, true, &["logAll"]),
        [Events, StatusWarning, StatusError, StatusFatal]
    );
    assert_eq!(passed(true, false, &["logAll"]), [StatusError, StatusFatal]);
    let mut logger = Logger::new(None, true);
    assert!(logger.set_debug_logging(true, &["logNope"]).is_err());
}
