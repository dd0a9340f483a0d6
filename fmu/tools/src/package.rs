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

/// Every archive entry, with the shared library (the release cdylib's bytes) under its FMI name.
pub fn fmu_entries(library: Vec<u8>) -> Vec<(String, Vec<u8>)> {
    let mut entries = archive_files();
    entries.insert(1, (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), library));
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
