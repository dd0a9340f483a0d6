//! The files that go into the FMU archive besides the binary, shared by the packager and the tests.
use funnel_mrac::config::{DEFAULT_CLASSICAL_GAINS, DEFAULT_FUNNEL_GAINS};
use funnel_mrac::{ControllerKind, Gains, DEFAULT_MISSION};

use crate::model::{default_gains_resource, DEFAULT_MISSION_RESOURCE};
use crate::{docs, model_description};

/// `resources/` content: (path inside resources/, bytes). Every controller kind has its default gains file;
/// baseline's is the classical file with `controller = baseline`.
pub fn resource_files() -> Vec<(String, Vec<u8>)> {
    let baseline = serde_json::to_string_pretty(&Gains::reference(ControllerKind::Baseline))
        .expect("gains serialize to JSON");
    vec![
        (
            default_gains_resource(ControllerKind::Funnel),
            DEFAULT_FUNNEL_GAINS.as_bytes().to_vec(),
        ),
        (
            default_gains_resource(ControllerKind::Classical),
            DEFAULT_CLASSICAL_GAINS.as_bytes().to_vec(),
        ),
        (
            default_gains_resource(ControllerKind::Baseline),
            (baseline + "\n").into_bytes(),
        ),
        (
            DEFAULT_MISSION_RESOURCE.to_string(),
            DEFAULT_MISSION.as_bytes().to_vec(),
        ),
    ]
}

/// Every archive entry except the shared library: (archive path, bytes).
pub fn archive_files() -> Vec<(String, Vec<u8>)> {
    let mut files = vec![(
        "modelDescription.xml".to_string(),
        model_description::generate().into_bytes(),
    )];
    files.extend(
        resource_files()
            .into_iter()
            .map(|(path, bytes)| (format!("resources/{path}"), bytes)),
    );
    files.push((
        "documentation/index.html".to_string(),
        docs::index_html().into_bytes(),
    ));
    files
}
