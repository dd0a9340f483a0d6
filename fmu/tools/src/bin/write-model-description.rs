//! Writes modelDescription/modelDescription.xml, its FMI 3.0 twin modelDescription/fmi3/modelDescription.xml and
//! the interface section of fmu/README.md from the variable table.
//!
//! `--check` only compares and exits 1 when a committed file is stale.
use std::process::ExitCode;

use fmu_tools::package::workspace_root;
use fmu_tools::{docs, model_description};

fn main() -> ExitCode {
    let check = std::env::args().skip(1).any(|a| a == "--check");
    let root = workspace_root();
    let readme = std::fs::read_to_string(root.join(docs::README_PATH)).unwrap_or_default();
    let readme = match docs::readme(&readme) {
        Ok(text) => text,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    // The README documents the X8's interface; another airframe's build writes only its modelDescription.
    let mut files = vec![
        (model_description::committed_path(), model_description::generate()),
        (
            model_description::committed_path_fmi3(),
            model_description::generate_fmi3(),
        ),
    ];
    if FunnelMRAC::airframe::NAME == "x8" {
        files.push((docs::README_PATH.to_string(), readme));
    }
    let mut stale = false;
    for (relative, text) in files {
        let path = root.join(&relative);
        let current = std::fs::read_to_string(&path).ok();
        if current.as_deref() == Some(text.as_str()) {
            println!("{relative}: up to date");
            continue;
        }
        if check {
            eprintln!(
                "{relative}: stale; run `cargo run -p funnel-mrac-fmu-tools --bin write-model-description`"
            );
            stale = true;
            continue;
        }
        if let Some(dir) = path.parent() {
            if let Err(e) = std::fs::create_dir_all(dir) {
                eprintln!("cannot create {}: {e}", dir.display());
                return ExitCode::FAILURE;
            }
        }
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        println!("{relative}: written");
    }
    if stale {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
