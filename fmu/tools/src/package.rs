//! The FMU archive: its entries and the zip writer, shared by the packager binary and the tests.
use std::io::Write as _;
use std::path::{Path, PathBuf};

use funnel_mrac::{ControllerKind, DEFAULT_MISSION};
use zip::write::FileOptions;
use zip::CompressionMethod;

use FunnelMRAC::airframe;
use FunnelMRAC::resources::{default_gains_resource, DEFAULT_MISSION_RESOURCE};
use FunnelMRAC::vars::MODEL_IDENTIFIER;

use crate::{docs, model_description};

/// The workspace root, where the committed generated files live (relative paths in this crate are to it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("fmu/tools/ sits inside the workspace")
        .to_path_buf()
}

/// `resources/` content: (path inside resources/, bytes). The airframe file, and every controller kind's default
/// gains file for it; baseline's is the classical file with `controller = baseline`.
pub fn resource_files() -> Vec<(String, Vec<u8>)> {
    let baseline = serde_json::to_string_pretty(&airframe::default_gains(ControllerKind::Baseline))
        .expect("gains serialize to JSON");
    vec![
        (
            airframe::RESOURCE.to_string(),
            airframe::AIRFRAME_JSON.as_bytes().to_vec(),
        ),
        (
            default_gains_resource(ControllerKind::Funnel),
            airframe::FUNNEL_GAINS_JSON.as_bytes().to_vec(),
        ),
        (
            default_gains_resource(ControllerKind::Classical),
            airframe::CLASSICAL_GAINS_JSON.as_bytes().to_vec(),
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

/// The FMI version of an archive: which modelDescription it carries and where its binary goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

impl Standard {
    pub fn model_description(self) -> String {
        match self {
            Self::Fmi2 => model_description::generate(),
            Self::Fmi3 => model_description::generate_fmi3(),
        }
    }

    /// The committed copy of [`Self::model_description`], relative to the workspace root.
    pub fn committed_path(self) -> String {
        match self {
            Self::Fmi2 => model_description::committed_path(),
            Self::Fmi3 => model_description::committed_path_fmi3(),
        }
    }

    /// The platform folder under binaries/: FMI 2.0's `linux64`, FMI 3.0's platform tuple.
    pub fn platform(self) -> &'static str {
        match self {
            Self::Fmi2 => "linux64",
            Self::Fmi3 => "x86_64-linux",
        }
    }
}

/// Every archive entry except the shared library: (archive path, bytes).
pub fn archive_files() -> Vec<(String, Vec<u8>)> {
    archive_files_for(Standard::Fmi2)
}

pub fn archive_files_for(standard: Standard) -> Vec<(String, Vec<u8>)> {
    let mut files = vec![(
        "modelDescription.xml".to_string(),
        standard.model_description().into_bytes(),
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

/// Every archive entry, with the shared library (the release cdylib's bytes) under its FMI name.
pub fn fmu_entries(library: Vec<u8>) -> Vec<(String, Vec<u8>)> {
    fmu_entries_for(Standard::Fmi2, library)
}

/// The same for either standard: one library exports both the fmi2* and the fmi3* functions.
pub fn fmu_entries_for(standard: Standard, library: Vec<u8>) -> Vec<(String, Vec<u8>)> {
    let mut entries = archive_files_for(standard);
    let binary = format!("binaries/{}/{MODEL_IDENTIFIER}.so", standard.platform());
    entries.insert(1, (binary, library));
    entries
}

/// Writes a deflate zip with forward-slash names (FMI 2.0.5 §2.3), the library executable.
pub fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = FileOptions::default().compression_method(CompressionMethod::Deflated);
    for (name, data) in entries {
        let mode = if name.ends_with(".so") { 0o755 } else { 0o644 };
        zip.start_file(name.as_str(), options.unix_permissions(mode))
            .and_then(|()| zip.write_all(data).map_err(Into::into))
            .map_err(|e| format!("cannot add {name} to {}: {e}", path.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("cannot finish {}: {e}", path.display()))?;
    Ok(())
}
