//! Hostile gains files and resource locations (issue 11, "hostile files"): each is refused with a message
//! that says what is wrong and where, or handled with a logged fallback to the built-in defaults.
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
fn a_device_as_gains_file_is_reported_as_not_a_regular_file() {
    let errors = configure_with_gains_file("/dev/null");
    assert!(
        errors
            .iter()
            .any(|m| m.contains("/dev/null is not a regular file")),
        "{errors:?}"
    );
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
    let (_, bytes) = fmu_tools::package::resource_files()
        .into_iter()
        .find(|(p, _)| p.ends_with("funnel.json"))
        .expect("the funnel gains ship as a resource");
    let mut json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    edit(&mut json);
    let path = scratch(name).join("gains.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    path
}

/// A funnel scalar the file breaks (the master did not set it) is blamed on the file, with both ways out.
#[test]
fn a_funnel_rule_broken_by_the_file_names_the_file_and_the_parameter() {
    let path = edited_gains("rule", |j| j["funnel"]["delta3"] = 0.05.into());
    let errors = configure_with_gains_file(path.to_str().unwrap());
    let file = path.display().to_string();
    assert_one_contains(
        &errors,
        &[
            &format!("funnel.delta3 from {file} is invalid"),
            "fix the file or set the parameter funnel.delta3",
        ],
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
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

/// A gains file with exactly these bytes, configured; returns every error logged.
fn configure_with_gains_bytes(name: &str, bytes: &[u8]) -> Vec<String> {
    let path = scratch(name).join("gains.json");
    std::fs::write(&path, bytes).unwrap();
    let errors = configure_with_gains_file(path.to_str().unwrap());
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
    errors
}

fn shipped_funnel_gains() -> String {
    let (_, bytes) = fmu_tools::package::resource_files()
        .into_iter()
        .find(|(p, _)| p.ends_with("funnel.json"))
        .expect("the funnel gains ship as a resource");
    String::from_utf8(bytes.to_vec()).unwrap()
}

fn assert_one_contains(errors: &[String], needles: &[&str]) {
    assert!(
        errors.iter().any(|m| needles.iter().all(|n| m.contains(n))),
        "expected an error containing {needles:?}, got {errors:?}"
    );
}

#[test]
fn an_empty_gains_file_is_invalid_json_at_its_start() {
    let errors = configure_with_gains_bytes("empty", b"");
    assert_one_contains(
        &errors,
        &["`gains`: invalid JSON at line 1, column 0", "EOF while parsing"],
    );
}

#[test]
fn a_truncated_gains_file_names_the_setting_it_ends_in() {
    let text = shipped_funnel_gains();
    // Cut right after `"eta_max":`, as a write that stopped mid-file leaves it.
    let at = text
        .find("\"eta_max\"")
        .expect("the shipped file sets funnel.eta_max");
    let cut = at + text[at..].find(':').unwrap() + 1;
    let errors = configure_with_gains_bytes("truncated", &text.as_bytes()[..cut]);
    assert_one_contains(
        &errors,
        &["`funnel.eta_max`: invalid JSON at line", "EOF while parsing"],
    );
}

#[test]
fn a_gains_file_that_is_not_utf8_is_named_so() {
    let mut bytes = shipped_funnel_gains().into_bytes();
    bytes[20] = 0xff;
    let errors = configure_with_gains_bytes("latin1", &bytes);
    assert_one_contains(&errors, &["cannot read the gains file", "valid UTF-8"]);
}

#[test]
fn arrays_nested_100000_levels_deep_are_named_by_json_path() {
    let depth = 100_000;
    let mut bytes = br#"{"funnel": {"q_m": "#.to_vec();
    bytes.extend(vec![b'['; depth]);
    bytes.extend(vec![b']'; depth]);
    bytes.extend_from_slice(b"}}");
    let errors = configure_with_gains_bytes("nested", &bytes);
    assert_one_contains(
        &errors,
        &["`funnel.q_m[0][0]`: expected a number, found an array"],
    );
}

/// 60 MB: a 3-vector given five million entries. Refused at the fourth, in well under a second.
#[test]
fn a_60_mb_gains_file_is_refused_at_the_setting_that_overflows() {
    let mut bytes = br#"{"outer": {"k_p": ["#.to_vec();
    bytes.reserve(60_000_020);
    while bytes.len() < 60_000_000 {
        bytes.extend_from_slice(b"0.123456789,");
    }
    bytes.extend_from_slice(b"0]}}");
    let started = std::time::Instant::now();
    let errors = configure_with_gains_bytes("huge", &bytes);
    assert_one_contains(&errors, &["`outer.k_p`: invalid JSON at line 1, column"]);
    eprintln!(
        "60 MB gains file refused in {:?} (file write included)",
        started.elapsed()
    );
}

#[test]
fn a_matrix_of_the_wrong_shape_is_named_with_its_expected_length() {
    let path = edited_gains("rows", |j| {
        j["outer"]["q"].as_array_mut().unwrap().pop();
    });
    let errors = configure_with_gains_file(path.to_str().unwrap());
    assert_one_contains(
        &errors,
        &["`outer.q`: invalid length 5, expected an array of length 6"],
    );
    let path = edited_gains("columns", |j| {
        j["funnel"]["q_m"][2].as_array_mut().unwrap().push(0.0.into());
    });
    let errors = configure_with_gains_file(path.to_str().unwrap());
    assert_one_contains(&errors, &["`funnel.q_m[2]`"]);
}

#[test]
fn a_number_beyond_f64_is_named_by_its_json_path() {
    let text = shipped_funnel_gains();
    let at = text.find("\"eta_max\"").unwrap();
    let colon = at + text[at..].find(':').unwrap() + 1;
    let end = colon + text[colon..].find([',', '\n', '}']).unwrap();
    let forged = format!("{} 1e400{}", &text[..colon], &text[end..]);
    let errors = configure_with_gains_bytes("1e400", forged.as_bytes());
    assert_one_contains(
        &errors,
        &["`funnel.eta_max`: invalid JSON at line", "number out of range"],
    );
}

#[test]
fn an_indefinite_q_is_named_with_its_smallest_eigenvalue() {
    let path = edited_gains("indefinite", |j| j["outer"]["q"][0][0] = (-5.0).into());
    let errors = configure_with_gains_file(path.to_str().unwrap());
    assert_one_contains(
        &errors,
        &[
            "`outer.q`",
            "must be positive definite, smallest eigenvalue is -5",
        ],
    );
}

/// A resources/ folder whose funnel gains ask for 3 kg, at `dir`/resources: an instance that reads it
/// reports vehicle.mass = 3, one that falls back to the built-in copy 2.025.
fn resources_at(dir: &std::path::Path) -> std::path::PathBuf {
    let resources = dir.join("resources");
    for (path, bytes) in fmu_tools::package::resource_files() {
        let target = resources.join(&path);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        let bytes = if path.ends_with("gains/funnel.json") {
            let mut j: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            j["vehicle"]["mass"] = 3.0.into();
            serde_json::to_vec(&j).unwrap()
        } else {
            bytes.to_vec()
        };
        std::fs::write(target, bytes).unwrap();
    }
    resources
}

/// Instantiates with `location` (`None`: NULL), initializes; (vehicle.mass in force, warnings).
fn fly_with_location(location: Option<&str>) -> (f64, Vec<String>) {
    let mut fmu = match location {
        Some(l) => Fmu::instantiate_with_location(l).expect("instantiates"),
        None => Fmu::instantiate_with_null_location().expect("instantiates"),
    };
    fmu.initialize(|_| {});
    assert!(fmu.messages(ERROR).is_empty(), "{:?}", fmu.log());
    (fmu.get_real("vehicle.mass"), fmu.messages(WARNING))
}

#[test]
fn resource_locations_that_name_a_local_folder_are_read() {
    let base = std::env::temp_dir().join(format!("funnel-mrac-uri-{}", std::process::id()));
    let spaced = resources_at(&base.join("with spaces"));
    let unicode = resources_at(&base.join("ünïcödé"));
    let plain = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let cases = [
        ("spaces raw", format!("file://{}", plain(&spaced))),
        (
            "spaces %20-encoded",
            format!("file://{}", plain(&spaced).replace(' ', "%20")),
        ),
        ("non-ASCII raw", format!("file://{}", plain(&unicode))),
        ("non-ASCII percent-encoded", file_uri(&unicode)),
        ("file://localhost/", format!("file://localhost{}", plain(&spaced))),
        ("file:/ (no authority)", format!("file:{}", plain(&unicode))),
    ];
    for (label, uri) in cases {
        let (mass, warnings) = fly_with_location(Some(&uri));
        assert_eq!(mass, 3.0, "{label}: {uri} was not read; warnings {warnings:?}");
        assert!(warnings.is_empty(), "{label}: {warnings:?}");
    }
    let _ = std::fs::remove_dir_all(base);
}

#[test]
fn resource_locations_that_name_no_local_folder_fall_back_with_a_warning_naming_them() {
    let base = std::env::temp_dir().join(format!("funnel-mrac-uri-fallback-{}", std::process::id()));
    let plain_path = resources_at(&base);
    let plain_path = plain_path.to_str().unwrap();
    let missing = format!("file://{}/no-such-folder/resources", base.display());
    let cases: [(&str, Option<&str>, String); 5] = [
        (
            "a plain path",
            Some(plain_path),
            format!("fmuResourceLocation \"{plain_path}\" is not a local file URI"),
        ),
        (
            "http://",
            Some("http://example.com/resources"),
            "fmuResourceLocation \"http://example.com/resources\" is not a local file URI".to_string(),
        ),
        ("empty", Some(""), "fmuResourceLocation \"\" is not a local file URI".to_string()),
        (
            "a missing resources/",
            Some(&missing),
            format!("default resource gains/funnel.json: no such file {}/no-such-folder/resources/gains/funnel.json", base.display()),
        ),
        ("NULL", None, "no fmuResourceLocation was given".to_string()),
    ];
    for (label, location, expected) in cases {
        let (mass, warnings) = fly_with_location(location);
        assert_eq!(mass, 2.025, "{label}: the built-in defaults fly");
        assert!(
            warnings
                .iter()
                .any(|m| m.contains(&expected) && m.contains("using the copy built into the library")),
            "{label}: expected {expected:?} in {warnings:?}"
        );
    }
    let _ = std::fs::remove_dir_all(base);
}
