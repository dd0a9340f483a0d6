//! Restricts the cdylib's dynamic symbol table to the fmi2* functions (exports.map), and embeds the airframe the
//! FMU is built for: the motor count is structural in FMI 2.0 (one `motor.thrust[i]` output per motor), so
//! `FUNNEL_MRAC_AIRFRAME` (a shipped name such as `quad`, or a path to an airframe file; default `x8`) selects it
//! at build time, with its default gains (`FUNNEL_MRAC_GAINS_DIR`, default `config/gains/<name>/`, the X8's
//! `config/gains/`).
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let map = manifest.join("exports.map");
    println!("cargo:rerun-if-changed=exports.map");
    println!("cargo:rerun-if-changed=build.rs");
    // GNU ld and lld both take a version script; other targets are not shipped.
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!(
            "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
            map.display()
        );
    }
    if let Err(e) = embed_airframe(&manifest) {
        panic!("FUNNEL_MRAC_AIRFRAME: {e}");
    }
}

fn embed_airframe(manifest: &Path) -> Result<(), String> {
    println!("cargo:rerun-if-env-changed=FUNNEL_MRAC_AIRFRAME");
    println!("cargo:rerun-if-env-changed=FUNNEL_MRAC_GAINS_DIR");
    let root = manifest.parent().expect("fmu/ sits inside the workspace");
    let choice = std::env::var("FUNNEL_MRAC_AIRFRAME").unwrap_or_else(|_| "x8".to_string());
    let file = if choice.ends_with(".json") || choice.contains('/') {
        root.join(&choice)
    } else {
        root.join("config/airframes").join(format!("{choice}.json"))
    };
    let text = std::fs::read_to_string(&file).map_err(|e| {
        format!("cannot read {} ({e}); give a shipped airframe name (x8, quad) or an airframe file path relative to the workspace", file.display())
    })?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: invalid JSON: {e}", file.display()))?;
    let name = json["name"]
        .as_str()
        .ok_or_else(|| format!("{}: `name` must be a string", file.display()))?;
    let motors = json["motors"]
        .as_array()
        .ok_or_else(|| format!("{}: `motors` must be an array", file.display()))?
        .len();
    let gains = match std::env::var("FUNNEL_MRAC_GAINS_DIR") {
        Ok(dir) => root.join(dir),
        Err(_) if root.join("config/gains").join(name).is_dir() => root.join("config/gains").join(name),
        Err(_) if name == "x8" => root.join("config/gains"),
        Err(_) => {
            return Err(format!(
                "no gains for airframe `{name}`: create config/gains/{name}/{{funnel,classical}}.json or set FUNNEL_MRAC_GAINS_DIR"
            ))
        }
    };
    let mut source =
        format!("/// The airframe this FMU is built for (`{name}`).\npub const NAME: &str = {name:?};\n");
    source += &format!(
        "/// Its motor count: the number of `motor.*[i]` variables.\npub const MOTORS: usize = {motors};\n"
    );
    for (constant, path) in [
        ("AIRFRAME_JSON", file.clone()),
        ("FUNNEL_GAINS_JSON", gains.join("funnel.json")),
        ("CLASSICAL_GAINS_JSON", gains.join("classical.json")),
    ] {
        let path = path
            .canonicalize()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        println!("cargo:rerun-if-changed={}", path.display());
        source += &format!(
            "pub const {constant}: &str = include_str!({:?});\n",
            path.display().to_string()
        );
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("airframe.rs");
    std::fs::write(&out, source).map_err(|e| format!("cannot write {}: {e}", out.display()))
}
