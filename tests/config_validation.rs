//! Construction-time validation: every condition of Theorem IV.1 (and of the pipeline) that a gains file can
//! violate gives an error naming the field, and broken files say where they are broken.
use funnel_mrac::config::{DEFAULT_CLASSICAL_GAINS, DEFAULT_FUNNEL_GAINS};
use funnel_mrac::{Airframe, ConfigError, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};

fn build(edit: impl FnOnce(&mut Gains)) -> Result<Controller, ConfigError> {
    let mut gains = Gains::reference(ControllerKind::Funnel);
    edit(&mut gains);
    Controller::new(&gains, &Airframe::x8(), None)
}

fn expect_error(what: &str, edit: impl FnOnce(&mut Gains), field: &str, rule_fragment: &str) {
    let err = match build(edit) {
        Ok(_) => panic!("{what}: accepted, expected an error on `{field}`"),
        Err(e) => e,
    };
    assert_eq!(err.field, field, "{what}: {err}");
    assert!(
        err.rule.contains(rule_fragment),
        "{what}: rule `{}` does not mention `{rule_fragment}`",
        err.rule
    );
    assert!(
        err.to_string().contains(field),
        "the message names the field: {err}"
    );
}

fn funnel(g: &mut Gains) -> &mut funnel_mrac::config::FunnelConfig {
    g.funnel.as_mut().unwrap()
}

#[test]
fn the_reference_gains_are_accepted() {
    for kind in [
        ControllerKind::Funnel,
        ControllerKind::Classical,
        ControllerKind::Baseline,
    ] {
        Controller::new(&Gains::reference(kind), &Airframe::x8(), None).unwrap();
    }
}

#[test]
fn every_theorem_condition_is_checked_with_the_field_named() {
    expect_error("δ2 ≤ 0", |g| funnel(g).delta2 = 0.0, "funnel.delta2", "> 0");
    expect_error(
        "δ3 ≤ δ2",
        |g| funnel(g).delta3 = 0.1,
        "funnel.delta3",
        "funnel.delta2",
    );
    expect_error(
        "δ3 ≤ e_min",
        |g| funnel(g).e_min = Some(0.2),
        "funnel.delta3",
        "e_min",
    );
    expect_error(
        "η_max ≤ δ1 + δ3",
        |g| funnel(g).eta_max = 0.25,
        "funnel.eta_max",
        "delta1 + delta3",
    );
    expect_error("ν ≥ λmin(Q)", |g| funnel(g).nu = 0.07, "funnel.nu", "λmin(Q)");
    expect_error("ν < 0", |g| funnel(g).nu = -0.01, "funnel.nu", "");
    expect_error(
        "η(t0) above its bound",
        |g| funnel(g).diameter0 = 0.1,
        "funnel.diameter0",
        "η(t0)",
    );
    expect_error(
        "η(t0) below its bound",
        |g| funnel(g).diameter0 = 0.4,
        "funnel.diameter0",
        "η(t0)",
    );
    expect_error(
        "Q_M indefinite",
        |g| funnel(g).q_m[0][0] = -1.0,
        "funnel.q_m",
        "semidefinite",
    );
    expect_error(
        "Q_M asymmetric",
        |g| funnel(g).q_m[0][1] = 0.5,
        "funnel.q_m",
        "symmetric",
    );
    expect_error(
        "u_max ≤ u_min",
        |g| funnel(g).u_max = 2.0,
        "funnel.u_max",
        "funnel.u_min",
    );
    expect_error("Δu_min ≤ 0", |g| funnel(g).du_min = 0.0, "funnel.du_min", "> 0");
    expect_error(
        "NaN η_max",
        |g| funnel(g).eta_max = f64::NAN,
        "funnel.eta_max",
        "",
    );
    expect_error("funnel without parameters", |g| g.funnel = None, "funnel", "");
}

#[test]
fn reference_model_lyapunov_and_adaptation_conditions_are_checked() {
    // A_ref = [0 I; −K_P −K_D] is Hurwitz iff every K_P, K_D entry is > 0.
    expect_error("K_D = 0", |g| g.outer.k_d[1] = 0.0, "outer.k_d[1]", "");
    expect_error("K_P < 0", |g| g.outer.k_p[2] = -1.0, "outer.k_p[2]", "");
    expect_error(
        "Q not positive definite",
        |g| g.outer.q[2][2] = -0.1,
        "outer.q",
        "positive definite",
    );
    expect_error(
        "Γx not positive",
        |g| g.outer.gamma_x[3] = 0.0,
        "outer.gamma_x[3]",
        "",
    );
    expect_error(
        "Γθ not positive",
        |g| g.inner.gamma_theta[0] = -2.0,
        "inner.gamma_theta[0]",
        "",
    );
    expect_error(
        "dead zone E1 ≤ E0",
        |g| g.outer.dead_zone.e1 = 0.004,
        "outer.dead_zone.e1",
        "outer.dead_zone.e0",
    );
    expect_error(
        "projection α ≥ 1",
        |g| g.outer.projection.alpha = 1.0,
        "outer.projection.semi_axis_kx",
        "alpha",
    );
    expect_error("mass ≤ 0", |g| g.vehicle.mass = 0.0, "vehicle.mass", "> 0");
}

#[test]
fn broken_files_name_the_place_and_the_problem() {
    let err = Gains::from_json_str("{ \"controller\": \"funnel\", ").unwrap_err();
    assert_eq!(err.field, "gains");
    assert!(err.rule.contains("line 1"), "{err}");

    let unknown = DEFAULT_FUNNEL_GAINS.replacen("\"eta_max\"", "\"eta_mx\"", 1);
    let err = Gains::from_json_str(&unknown).unwrap_err();
    assert!(err.rule.contains("eta_mx"), "the unknown field is named: {err}");

    let wrong_kind = DEFAULT_FUNNEL_GAINS.replacen("\"funnel\"", "\"funel\"", 1);
    let err = Gains::from_json_str(&wrong_kind).unwrap_err();
    assert!(err.rule.contains("funel"), "{err}");

    let wrong_yaw = DEFAULT_FUNNEL_GAINS.replacen("\"smooth\"", "\"smoth\"", 1);
    let err = Gains::from_json_str(&wrong_yaw).unwrap_err();
    assert!(
        err.rule.contains("smoth") && err.rule.contains("tangent_step"),
        "the bad yaw_reference and the choices are named: {err}"
    );

    let dir = std::env::temp_dir().join(format!("funnel-mrac-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.json");
    std::fs::write(&path, "{\n  \"controller\": 3\n}\n").unwrap();
    let err = Gains::from_file(&path).unwrap_err();
    assert!(err.field.contains("broken.json"), "the file is named: {err}");
    assert!(err.rule.contains("line 2"), "{err}");
    let err = Gains::from_file(&dir.join("missing.json")).unwrap_err();
    assert!(
        err.field.contains("missing.json") && err.rule.contains("cannot read"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();

    let err = Mission::from_json_str("[1, 2]").unwrap_err();
    assert!(!err.to_string().is_empty());
}

#[test]
fn funnel_and_classical_files_share_every_common_gain() {
    let parse = |text: &str| -> serde_json::Map<String, serde_json::Value> {
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        let map = v.as_object_mut().unwrap();
        map.remove("controller");
        map.remove("funnel");
        map.clone()
    };
    assert_eq!(parse(DEFAULT_FUNNEL_GAINS), parse(DEFAULT_CLASSICAL_GAINS));
    let classical = Gains::from_json_str(DEFAULT_CLASSICAL_GAINS).unwrap();
    assert_eq!(classical.controller, ControllerKind::Classical);
    assert!(
        classical.funnel.is_none(),
        "the classical file has no funnel (H ≡ 1, M = 0)"
    );
}

#[test]
fn the_shipped_mission_loads() {
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    Controller::new(
        &Gains::reference(ControllerKind::Funnel),
        &Airframe::x8(),
        Some(&mission),
    )
    .unwrap();
}
