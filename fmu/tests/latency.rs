//! The `latency` parameter (latency compensation, beyond the paper) through the exported functions: its range and
//! refusal, its read-back, the ticks it gives (the core's `Controller::with_latency`, bit for bit), and the command
//! history in the FMU state: saved, restored and serialized bit-identically, and validated on restore.
mod common;

use common::*;
use funnel_mrac::controller::{Measurement, ReferenceInput};
use funnel_mrac::latency::MAX_LATENCY;
use funnel_mrac::{Controller, ControllerKind, Mission};
use FunnelMRAC::ffi;
use FunnelMRAC::model::ModelData;
use FunnelMRAC::snapshot::{decode, encode};

const LATENCY: f64 = 0.0075;

fn compensated(latency: f64) -> Fmu {
    let mut fmu = Fmu::new();
    fmu.initialize(|f| assert_eq!(f.set_real("latency", latency), OK, "{}", f.last_error()));
    fmu
}

fn core_measurement(m: &[f64; 13]) -> Measurement {
    let v = |i: usize| nalgebra::Vector3::new(m[i], m[i + 1], m[i + 2]);
    Measurement {
        position: v(0),
        velocity: v(3),
        quaternion: [m[6], m[7], m[8], m[9]],
        omega: v(10),
    }
}

#[test]
fn latency_outside_its_range_is_refused_naming_it_and_nothing_is_stored() {
    let mut fmu = Fmu::new();
    let enter = |fmu: &mut Fmu| {
        assert_eq!(fmu.setup(0.0, None), OK);
        assert_eq!(fmu.enter(), OK);
    };
    enter(&mut fmu);
    assert_eq!(fmu.get_real("latency"), 0.0, "off unless declared");
    for bad in [-1e-3, MAX_LATENCY * 1.001, 1.0, f64::NAN, f64::INFINITY] {
        fmu.clear_log();
        assert_eq!(fmu.set_real("latency", 0.001), OK);
        assert_eq!(fmu.set_real("latency", bad), ERROR, "latency = {bad} accepted");
        let error = fmu.last_error();
        assert!(error.contains("`latency`"), "{error}");
        if bad.is_finite() {
            assert!(
                error.contains(&format!("declared for [0, {MAX_LATENCY}] s")),
                "{error}"
            );
        }
        assert_eq!(fmu.get_real("latency"), 0.001, "nothing was stored");
        assert_eq!(ffi::fmi2Reset(fmu.c), OK);
        enter(&mut fmu);
    }
    for good in [0.0, 0.001, MAX_LATENCY] {
        assert_eq!(fmu.set_real("latency", good), OK, "{}", fmu.last_error());
        assert_eq!(fmu.get_real("latency"), good);
    }
    assert_eq!(fmu.exit(), OK, "{}", fmu.last_error());
    assert_eq!(
        fmu.get_real("latency"),
        MAX_LATENCY,
        "reads back the value in force"
    );
    assert_eq!(
        fmu.set_real("latency", 0.0),
        ERROR,
        "a fixed parameter after initialization"
    );
}

/// The FMU's ticks are the core's with the same latency, bit for bit; latency = 0 set explicitly is the default.
#[test]
fn the_ticks_are_the_cores_with_the_declared_latency() {
    let gains = FunnelMRAC::airframe::default_gains(ControllerKind::Funnel);
    let airframe = FunnelMRAC::airframe::embedded().unwrap();
    let mission = Mission::from_json_str(funnel_mrac::DEFAULT_MISSION).unwrap();
    let output_vrs = real_output_vrs();
    for latency in [0.0, H, LATENCY, 2.0 * H] {
        let mut core = Controller::new(&gains, &airframe, Some(&mission))
            .unwrap()
            .with_latency(latency)
            .unwrap();
        let mut fmu = compensated(latency);
        let outputs = fmu.run(0, 50);
        for (k, row) in outputs.iter().enumerate() {
            let out = core
                .step(&core_measurement(&measurement(k)), &ReferenceInput::Mission, H)
                .unwrap();
            let flat = FunnelMRAC::flat::flatten(&out);
            let expected: Vec<f64> = output_vrs
                .iter()
                .map(|vr| {
                    let name = &FunnelMRAC::vars::variables()[*vr as usize].name;
                    flat[flat_slot(name)]
                })
                .collect();
            assert_eq!(
                bits(std::slice::from_ref(row)),
                bits(&[expected]),
                "latency {latency}, tick {k}"
            );
        }
    }
    let mut plain = Fmu::new();
    plain.initialize(|_| {});
    let default = plain.run(0, 50);
    assert_eq!(bits(&compensated(0.0).run(0, 50)), bits(&default));
    assert_ne!(
        bits(&compensated(LATENCY).run(0, 50)),
        bits(&default),
        "the prediction changes the ticks"
    );
}

/// The command history travels with the FMU state: get/set and serialize/deserialize continue bit-identically,
/// in this instance and in a fresh one that never declared a latency.
#[test]
fn a_state_with_a_command_history_continues_bit_identically() {
    let mut fmu = compensated(LATENCY);
    fmu.run(0, 40);
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    let saved = decode(&blob).unwrap();
    let commands = saved.controller_state.as_ref().unwrap().commands;
    assert_eq!(
        commands.commands().len(),
        2,
        "7.5 ms reaches into two 5-ms commands"
    );
    let t = fmu.time;
    let expected = fmu.run(40, 60);

    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, state), OK, "{}", fmu.last_error());
    fmu.time = t;
    assert_eq!(bits(&fmu.run(40, 60)), bits(&expected), "fmi2SetFMUstate");

    let mut fresh = Fmu::new();
    let (status, restored) = fresh.deserialize(&blob);
    assert_eq!(status, OK, "{}", fresh.last_error());
    assert_eq!(
        ffi::fmi2SetFMUstate(fresh.c, restored),
        OK,
        "{}",
        fresh.last_error()
    );
    fresh.free_state(restored);
    assert_eq!(
        fresh.get_real("latency"),
        LATENCY,
        "the parameter travels with the state"
    );
    fresh.time = t;
    assert_eq!(
        bits(&fresh.run(40, 60)),
        bits(&expected),
        "deserialized into a fresh instance"
    );

    let (status, again) = fmu.deserialize(&blob);
    assert_eq!(status, OK);
    assert_eq!(
        fmu.serialize(again),
        blob,
        "the same state serializes to the same bytes"
    );
    fmu.free_state(again);
    fmu.free_state(state);
}

/// A history the declared latency cannot have left, a non-finite command, or a latency outside its range is
/// refused by fmi2SetFMUstate naming it; the good state restores afterwards and continues bit-identically.
#[test]
fn a_restored_history_is_validated_against_the_declared_latency() {
    let mut fmu = compensated(LATENCY);
    fmu.run(0, 40);
    let state = fmu.get_state();
    let good = decode(&fmu.serialize(state)).unwrap();
    let t = fmu.time;
    let expected = bits(&fmu.run(40, 5));
    type Forge = fn(&mut ModelData);
    let forgeries: [(&str, Forge, &str); 5] = [
        (
            "the configuration's latency set to 0 with the history kept",
            |d| d.configuration.as_mut().unwrap().latency = 0.0,
            "`commands`: must be empty: no latency is declared (latency = 0)",
        ),
        (
            "a latency shorter than the history",
            |d| d.configuration.as_mut().unwrap().latency = 0.004,
            "holds command 1 although the 1 newer ones already cover the declared latency 0.004 s",
        ),
        (
            "a NaN thrust in the history",
            |d| {
                let s = d.controller_state.as_mut().unwrap();
                let mut commands = s.commands.commands().to_vec();
                commands[1].thrust = f64::NAN;
                s.commands = funnel_mrac::latency::CommandHistory::from_slice(&commands);
            },
            "`commands[1].thrust`: must be finite",
        ),
        (
            "the parameter outside its range",
            |d| d.parameters.latency = 1.0,
            "parameter `latency` = 1 is not finite or outside its declared range",
        ),
        (
            "the configuration's latency outside its range",
            |d| d.configuration.as_mut().unwrap().latency = -0.01,
            "the saved configuration no longer validates: `latency`",
        ),
    ];
    for (label, forge, named) in forgeries {
        let mut forged = good.clone();
        forge(&mut forged);
        fmu.clear_log();
        let (status, st) = fmu.deserialize(&encode(&forged));
        assert_eq!(status, OK, "{label}: the checksum is valid, the blob decodes");
        assert_eq!(ffi::fmi2SetFMUstate(fmu.c, st), ERROR, "{label} was restored");
        fmu.free_state(st);
        let errors = fmu.messages(ERROR);
        assert!(
            errors.iter().any(|m| m.contains(named)),
            "{label}: no error naming {named:?}: {errors:?}"
        );
        assert_eq!(
            ffi::fmi2SetFMUstate(fmu.c, state),
            OK,
            "{label}: the good state restores"
        );
        fmu.time = t;
        assert_eq!(
            bits(&fmu.run(40, 5)),
            expected,
            "{label}: continues bit-identically"
        );
    }
    fmu.free_state(state);
}
