//! Packs build/FunnelMRAC.fmu: modelDescription.xml, binaries/linux64/FunnelMRAC.so (the release cdylib,
//! renamed), resources/ (default gains for every controller kind and the mission) and documentation/.
//!
//! Usage: `package-fmu --out build/FunnelMRAC.fmu [--library target/release/libFunnelMRAC.so]`.
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use zip::write::FileOptions;
use zip::CompressionMethod;
use FunnelMRAC::model_description;
use FunnelMRAC::package::archive_files;
use FunnelMRAC::vars::MODEL_IDENTIFIER;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu/ sits inside the workspace")
        .to_path_buf()
}

struct Args {
    out: PathBuf,
    library: PathBuf,
}

fn parse_args() -> Result<Args, String> {
    let mut out = None;
    let mut library = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--out" => out = args.next().map(PathBuf::from),
            "--library" => library = args.next().map(PathBuf::from),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    let out = out.ok_or("--out <path.fmu> is required")?;
    let library = library.unwrap_or_else(|| {
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| workspace_root().join("target"));
        target.join("release").join(format!("lib{MODEL_IDENTIFIER}.so"))
    });
    Ok(Args { out, library })
}

fn entries(library: &Path) -> Result<Vec<(String, Vec<u8>)>, String> {
    let so = std::fs::read(library).map_err(|e| {
        format!(
            "cannot read the shared library {}: {e}; build it first with `cargo build --release -p funnel-mrac-fmu`",
            library.display()
        )
    })?;
    let mut entries = archive_files();
    entries.insert(1, (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), so));
    Ok(entries)
}

fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = FileOptions::default().compression_method(CompressionMethod::Deflated);
    for (name, data) in entries {
        let options = if name.ends_with(".so") {
            options.unix_permissions(0o755)
        } else {
            options.unix_permissions(0o644)
        };
        zip.start_file(name.as_str(), options)
            .and_then(|()| zip.write_all(data).map_err(Into::into))
            .map_err(|e| format!("cannot add {name} to {}: {e}", path.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("cannot finish {}: {e}", path.display()))?;
    Ok(())
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    let entries = entries(&args.library)?;
    let committed = workspace_root().join(model_description::COMMITTED_PATH);
    let generated = entries
        .iter()
        .find(|(name, _)| name == "modelDescription.xml")
        .map(|(_, b)| b.as_slice());
    if std::fs::read(&committed).ok().as_deref() != generated {
        eprintln!(
            "warning: {} differs from the table; run `cargo run -p funnel-mrac-fmu --bin write-model-description`",
            committed.display()
        );
    }
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    // Written next to the target and renamed, so a concurrent reader never sees half an archive.
    let partial = args.out.with_extension("fmu.partial");
    write_zip(&partial, &entries)?;
    std::fs::rename(&partial, &args.out)
        .map_err(|e| format!("cannot move {} to {}: {e}", partial.display(), args.out.display()))?;
    println!("wrote {} ({} entries)", args.out.display(), entries.len());
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("package-fmu: {e}");
            ExitCode::FAILURE
        }
    }
}
