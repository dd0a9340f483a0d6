//! Hostile gains files and resource locations are refused with a message that says what is wrong
//! (issue 11, "hostile files"); the other cases (empty, truncated, not UTF-8, deep nesting, huge, …) are
//! in robustness.rs.
mod common;

use common::*;

/// Sets `gains_file`, then runs setup → enter → exit; returns every error logged.
fn configure_with_gains_file(value: &str) -> Vec<String> {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.set_string("gains_file", value), OK);
    assert_eq!(fmu.setup(0.0, None), OK);
    if fmu.enter() == OK {
        assert_eq!(fmu.exit(), ERROR, "a gains file {value} must be refused");
    }
    fmu.messages(ERROR)
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("funnel-mrac-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_directory_as_gains_file_is_reported_as_a_directory() {
    let dir = scratch("dir");
    let errors = configure_with_gains_file(dir.to_str().unwrap());
    assert!(
        errors.iter().any(|m| m.contains("is a directory, not a file")),
        "{errors:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_symlink_loop_as_gains_file_is_reported_as_such() {
    let dir = scratch("loop");
    let (a, b) = (dir.join("a.json"), dir.join("b.json"));
    std::os::unix::fs::symlink(&b, &a).unwrap();
    std::os::unix::fs::symlink(&a, &b).unwrap();
    let errors = configure_with_gains_file(a.to_str().unwrap());
    assert!(
        errors
            .iter()
            .any(|m| m.contains("cannot be opened") && m.contains("symbolic links")),
        "{errors:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_non_local_resource_location_is_named_in_the_fallback_warning() {
    let mut fmu = Fmu::instantiate_with_location("http://example.com/resources").expect("instantiates");
    fmu.initialize(|_| {});
    let warnings = fmu.messages(WARNING);
    assert!(
        warnings.iter().any(
            |m| m.contains("\"http://example.com/resources\" is not a local file URI")
                && m.contains("using the copy built into the library")
        ),
        "{warnings:?}"
    );
    assert!(
        !warnings
            .iter()
            .any(|m| m.contains("no fmuResourceLocation was given")),
        "{warnings:?}"
    );
}

/// The shipped funnel gains with `edit` applied, written to a scratch file.
fn edited_gains(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> std::path::PathBuf {
    let (_, bytes) = FunnelMRAC::package::resource_files()
        .into_iter()
        .find(|(p, _)| p.ends_with("funnel.json"))
        .expect("the funnel gains ship as a resource");
    let mut json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    edit(&mut json);
    let path = scratch(name).join("gains.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    path
}

#[test]
fn a_number_given_as_a_string_is_named_by_its_json_path() {
    let path = edited_gains("string", |j| j["funnel"]["eta_max"] = "0.3".into());
    let errors = configure_with_gains_file(path.to_str().unwrap());
    assert!(
        errors
            .iter()
            .any(|m| m.contains("`funnel.eta_max`: expected a number, found the string \"0.3\"")),
        "{errors:?}"
    );
}

#[test]
fn a_matrix_of_the_wrong_type_is_named_by_its_json_path() {
    let path = edited_gains("shape", |j| j["funnel"]["eta_max"] = serde_json::json!([1, 2]));
    let errors = configure_with_gains_file(path.to_str().unwrap());
    assert!(
        errors
            .iter()
            .any(|m| m.contains("`funnel.eta_max`: expected a number, found an array")),
        "{errors:?}"
    );
}
