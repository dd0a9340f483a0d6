//! Packs build/FunnelMRAC.fmu: modelDescription.xml, binaries/linux64/FunnelMRAC.so (the release cdylib,
//! renamed), resources/ (default gains for every controller kind and the mission) and documentation/.
//!
//! Usage: `package-fmu --out build/FunnelMRAC.fmu [--fmi3] [--library target/release/libFunnelMRAC.so]`;
//! `--fmi3` writes the FMI 3.0 Co-Simulation FMU (the FMI 3.0 modelDescription, binaries/x86_64-linux/) of the
//! same library.
use std::path::PathBuf;
use std::process::ExitCode;

use fmu_tools::package::{fmu_entries_for, workspace_root, write_zip, Standard};
use funnel_mrac::{Controller, ControllerKind};
use FunnelMRAC::vars::MODEL_IDENTIFIER;

struct Args {
    out: PathBuf,
    library: PathBuf,
    standard: Standard,
}

fn parse_args() -> Result<Args, String> {
    let mut out = None;
    let mut library = None;
    let mut standard = Standard::Fmi2;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--out" => out = args.next().map(PathBuf::from),
            "--library" => library = args.next().map(PathBuf::from),
            "--fmi3" => standard = Standard::Fmi3,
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
    Ok(Args {
        out,
        library,
        standard,
    })
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    let so = std::fs::read(&args.library).map_err(|e| {
        format!(
            "cannot read the shared library {}: {e}; build it first with `cargo build --release -p funnel-mrac-fmu`",
            args.library.display()
        )
    })?;
    // Bad airframe or gains files are refused here, before an FMU that could not configure is written.
    let airframe =
        FunnelMRAC::airframe::embedded().map_err(|e| format!("the airframe file is invalid: {e}"))?;
    for kind in [ControllerKind::Funnel, ControllerKind::Classical] {
        let gains = FunnelMRAC::airframe::default_gains_checked(kind)
            .map_err(|e| format!("the {} gains are invalid: {e}", kind.name()))?;
        Controller::new(&gains, &airframe, None).map_err(|e| {
            format!(
                "the {} gains do not validate for airframe `{}`: {e}",
                kind.name(),
                airframe.name
            )
        })?;
    }
    let entries = fmu_entries_for(args.standard, so);
    let committed = workspace_root().join(args.standard.committed_path());
    let generated = entries
        .iter()
        .find(|(name, _)| name == "modelDescription.xml")
        .map(|(_, b)| b.as_slice());
    if std::fs::read(&committed).ok().as_deref() != generated {
        eprintln!(
            "warning: {} differs from the table; run `cargo run -p funnel-mrac-fmu-tools --bin write-model-description`",
            committed.display()
        );
    }
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    // Written next to the target under a per-process name and renamed: a concurrent reader never sees half
    // an archive, and two packagers running at once do not write the same file.
    let partial = args
        .out
        .with_extension(format!("fmu.{}.partial", std::process::id()));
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
