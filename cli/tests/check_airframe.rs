//! `funnel-mrac check-airframe`: the core's verdict on a file with plant-only overrides, as the Python plant
//! reads it (one JSON line, exit status 0 / 1 / 2).
use std::io::Write;
use std::process::{Command, Output, Stdio};

use funnel_mrac::airframe::SHIPPED_AIRFRAMES;
use funnel_mrac::Airframe;
use funnel_mrac_cli::{check_airframe, Override};
use serde_json::{json, Value};

fn shipped(name: &str) -> &'static str {
    SHIPPED_AIRFRAMES.iter().find(|(n, _)| *n == name).unwrap().1
}

fn set(key: &str, value: &str) -> Override {
    Override::parse(&format!("{key}={value}")).unwrap()
}

fn run(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_funnel-mrac"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn overrides_set_numbers_by_their_json_path_and_the_result_is_checked() {
    let base = Airframe::shipped("quad").unwrap();
    let changed = check_airframe(
        shipped("quad"),
        &[
            set("mass", "1.2689759999999999"),
            set("inertia_scale", "2"),
            set("motors[3].efficiency", "0"),
            set("motors[1].spin", "1"),
            set("motors[1].spin", "-1.0"),
        ],
    )
    .unwrap();
    // Exactly the number given (Python's text of a campaign's 1.2 × 1.05748 kg: 17 digits, past serde_json's
    // exact fast path) and exactly twice each entry.
    assert_eq!(changed.mass, 1.2 * 1.05748);
    for (row, base_row) in changed.inertia.iter().zip(base.inertia) {
        assert_eq!(*row, base_row.map(|x| x * 2.0));
    }
    assert_eq!(changed.motors[3].efficiency, 0.0);
    assert_eq!(
        changed.motors[1].spin, -1,
        "an integral value sets an integer field"
    );
    assert_eq!(changed.motors[0], base.motors[0]);

    let refused = |o: Override| check_airframe(shipped("quad"), &[o]).unwrap_err();
    let e = refused(set("mass", "-1"));
    assert_eq!(
        (e.field.as_str(), e.rule.as_str()),
        ("mass", "must be > 0, got -1")
    );
    let e = refused(set("motors[4].efficiency", "0.5"));
    assert_eq!(e.field, "motors[4].efficiency");
    assert!(e.rule.contains("`motors` has 4 entries (0..3)"), "{e}");
    let e = refused(set("masss", "1"));
    assert!(e.rule.contains("there is no field `masss`"), "{e}");
    assert!(refused(set("motors[0]", "1")).rule.contains("not a number field"));
    assert!(refused(set("name", "1")).rule.contains("not a number field"));
    assert!(refused(set("mass", "nan")).rule.contains("finite"));
    assert!(refused(set("mass", "True"))
        .rule
        .contains("must be a number, got \"True\""));
    assert!(refused(set("inertia_scale", "0")).rule.contains("> 0"));
    assert!(refused(set("motors[0].spin", "0.5"))
        .rule
        .contains("whole number"));
    let e = refused(set("motors[2].efficiency", "1.5"));
    assert_eq!(
        e.field, "motors[2].efficiency",
        "the core's rule, at the override's path"
    );
}

#[test]
fn a_broken_file_with_overrides_is_reported_as_without_them() {
    let cut = &shipped("x8")[..200];
    assert_eq!(
        check_airframe(cut, &[set("mass", "2")]).unwrap_err(),
        Airframe::from_json_str(cut).unwrap_err()
    );
    let mut typo: Value = serde_json::from_str(shipped("x8")).unwrap();
    typo["mas"] = json!(2.0);
    let e = check_airframe(&typo.to_string(), &[set("mass", "2")]).unwrap_err();
    assert_eq!(e.field, "mas");
    assert!(e.rule.contains("unknown field"), "{e}");
}

#[test]
fn the_binary_prints_the_normalized_airframe_or_the_error_as_json() {
    let ok = run(&["check-airframe", "-", "--json"], shipped("quad"));
    assert_eq!(ok.status.code(), Some(0));
    let normalized: Airframe = serde_json::from_slice(&ok.stdout).unwrap();
    assert_eq!(normalized, Airframe::shipped("quad").unwrap());

    let mut bad: Value = serde_json::from_str(shipped("quad")).unwrap();
    bad["motors"][2]["spin"] = json!(0);
    let refused = run(&["check-airframe", "-", "--json"], &bad.to_string());
    assert_eq!(refused.status.code(), Some(1));
    let error: Value = serde_json::from_slice(&refused.stdout).unwrap();
    assert_eq!(error["field"], "motors[2].spin");
    assert_eq!(
        error["message"],
        "`motors[2].spin`: must be +1 (counter-clockwise) or -1 (clockwise), got 0"
    );

    let heavier = run(
        &["check-airframe", "-", "--set", "mass=3.5", "--json"],
        shipped("x8"),
    );
    let normalized: Value = serde_json::from_slice(&heavier.stdout).unwrap();
    assert_eq!(normalized["mass"], 3.5);

    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../config/airframes/x8.json");
    let human = run(&["check-airframe", file], "");
    assert_eq!(human.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&human.stdout).contains("airframe `x8` with 8 motors is valid"));
    let missing = run(&["check-airframe", "no/such.json"], "");
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("cannot read the airframe file"));

    for usage in [
        &["check-airframe"][..],
        &["check-airframe", "-", "--set", "mass"],
        &["fly", "-"],
        &[],
    ] {
        let out = run(usage, "");
        assert_eq!(out.status.code(), Some(2), "{usage:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("usage: funnel-mrac check-airframe"));
    }
}
