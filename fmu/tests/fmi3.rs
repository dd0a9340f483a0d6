//! The FMI 3.0 interface: the same model as FMI 2.0 behind the fmi3* functions. Without Event Mode it flies bit
//! for bit like the FMI 2.0 FMU; with Event Mode the tick at t is read in the event at t and the step flies that
//! same tick; the refusal rules and messages are FMI 2.0's in FMI 3.0's names.
mod common;

use std::ffi::{c_char, CString};

use common::fmi3::Fmu3;
use common::{bits, core_first_tick, measurement, vr, Fmu, ERROR, H, MEASUREMENT, OK};
use FunnelMRAC::dialect::{self, TICK_VR, TIME_VR};
use FunnelMRAC::fmi3 as f3;
use FunnelMRAC::machine::MachineState;

const TICKS: usize = 300;

/// The FMI 2.0 FMU's outputs after each of `TICKS` steps with `measurement(k)`.
fn fmi2_run() -> Vec<Vec<f64>> {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    fmu.run(0, TICKS)
}

/// Every message an FMI 3.0 instance logged speaks FMI 3.0.
fn assert_fmi3_words(fmu: &Fmu3) {
    for record in fmu.log() {
        assert!(
            !record.message.contains("fmi2") && !record.message.contains("stepComplete"),
            "an FMI 3.0 message in FMI 2.0 words: {}",
            record.message
        );
    }
}

#[test]
fn without_event_mode_the_fmi3_instance_flies_the_fmi2_outputs_bit_for_bit() {
    let expected = fmi2_run();
    let mut fmu = Fmu3::new(false);
    fmu.initialize();
    assert_eq!(fmu.state(), MachineState::StepComplete);
    let mut got = Vec::new();
    for k in 0..TICKS {
        assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(k)), OK);
        let step = fmu.do_step(H);
        assert!(
            step.status <= common::WARNING,
            "fmi3DoStep at tick {k}: {}",
            fmu.last_error()
        );
        assert!(!step.event_handling_needed && !step.early_return && !step.terminate);
        assert_eq!(step.last_successful_time, fmu.time);
        got.push(fmu.outputs());
    }
    assert_eq!(bits(&got), bits(&expected));
    assert_fmi3_words(&fmu);
}

#[test]
fn in_event_mode_the_tick_at_t_is_read_in_the_event_and_the_step_flies_that_tick() {
    let expected = fmi2_run();
    let mut fmu = Fmu3::new(true);
    fmu.initialize();
    assert_eq!(
        fmu.state(),
        MachineState::EventMode,
        "exit with eventModeUsed enters Event Mode"
    );
    for (k, after_step) in expected.iter().enumerate() {
        assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(k)), OK);
        assert_eq!(fmu.set_tick(), OK, "{}", fmu.last_error());
        // The thrusts of the tick at t_k, from the measurement just set: FMI 2.0 shows them only after
        // fmi2DoStep(t_k, h).
        assert_eq!(
            bits(&[fmu.outputs()]),
            bits(std::slice::from_ref(after_step)),
            "tick {k} in the event"
        );
        assert_eq!(fmu.update_discrete_states(), (OK, false, false));
        assert_eq!(f3::fmi3EnterStepMode(fmu.c), OK);
        let step = fmu.do_step(H);
        assert!(
            step.status <= common::WARNING,
            "fmi3DoStep at tick {k}: {}",
            fmu.last_error()
        );
        assert!(
            step.event_handling_needed,
            "a step ending on a tick asks for event handling"
        );
        assert_eq!(
            bits(&[fmu.outputs()]),
            bits(std::slice::from_ref(after_step)),
            "tick {k} after the step"
        );
        assert_eq!(f3::fmi3EnterEventMode(fmu.c), OK);
    }
    assert_fmi3_words(&fmu);
}

#[test]
fn event_mode_without_the_clock_flies_like_fmi2() {
    // fmpy's simulate_fmu with use_event_mode enters Event Mode at every tick but never activates the clock.
    let expected = fmi2_run();
    let mut fmu = Fmu3::new(true);
    fmu.initialize();
    assert_eq!(fmu.update_discrete_states(), (OK, false, false));
    assert_eq!(f3::fmi3EnterStepMode(fmu.c), OK);
    for (k, after_step) in expected.iter().enumerate() {
        assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(k)), OK);
        assert!(fmu.do_step(H).event_handling_needed);
        assert_eq!(f3::fmi3EnterEventMode(fmu.c), OK);
        assert_eq!(fmu.update_discrete_states().0, OK);
        assert_eq!(f3::fmi3EnterStepMode(fmu.c), OK);
        assert_eq!(
            bits(&[fmu.outputs()]),
            bits(std::slice::from_ref(after_step)),
            "tick {k}"
        );
    }
}

#[test]
fn inputs_set_after_the_clock_are_the_ones_the_tick_reads() {
    let mut fmu = Fmu3::new(true);
    fmu.initialize();
    assert_eq!(fmu.set_tick(), OK);
    let first = fmu.outputs();
    let other = measurement(40);
    assert_eq!(fmu.set_reals(&MEASUREMENT, &other), OK);
    let thrust = common::flat_slot("motor.thrust[1]");
    let again = fmu.outputs();
    assert_ne!(
        first[thrust], again[thrust],
        "the tick must follow the new measurement"
    );
    assert_eq!(
        again[thrust].to_bits(),
        core_first_tick(&other).motor_thrust[0].to_bits()
    );
    // Deactivated before anything was read, the outputs are still that tick's.
    assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(0)), OK);
    assert_eq!(f3::fmi3SetClock(fmu.c, &TICK_VR, 1, &0u8), OK);
    assert_eq!(fmu.outputs()[thrust].to_bits(), first[thrust].to_bits());
}

#[test]
fn a_step_of_several_ticks_after_an_event_is_fmi2s_step() {
    // The previewed tick is one tick of 5 ms; a 10-ms step is flown as two ticks with the inputs held.
    let mut two = Fmu::new();
    two.initialize(|_| {});
    assert_eq!(two.do_step(2.0 * H), OK);
    let mut three = Fmu3::new(true);
    three.initialize();
    assert_eq!(three.set_tick(), OK);
    assert_eq!(f3::fmi3EnterStepMode(three.c), OK);
    assert_eq!(three.do_step(2.0 * H).status, OK);
    assert_eq!(bits(&[three.outputs()]), bits(&[two.outputs()]));
}

#[test]
fn value_references_are_checked_against_the_fmi3_types() {
    let mut fmu = Fmu3::new(false);
    fmu.initialize();
    let controller = vr("controller");
    let mut i32s = [0i32];
    assert_eq!(
        f3::fmi3GetInt32(fmu.c, &controller, 1, i32s.as_mut_ptr(), 1),
        ERROR
    );
    assert!(
        fmu.last_error()
            .contains("is `controller`, a Int64 variable; use fmi3Get/SetInt64"),
        "{}",
        fmu.last_error()
    );
    let mut i64s = [0i64];
    assert_eq!(f3::fmi3GetInt64(fmu.c, &controller, 1, i64s.as_mut_ptr(), 1), OK);
    assert_eq!(i64s[0], 1, "funnel");
    let case = vr("funnel.case");
    assert_eq!(f3::fmi3GetInt32(fmu.c, &case, 1, i32s.as_mut_ptr(), 1), OK);
    let (status, _) = fmu.get_float64(&[TICK_VR]);
    assert_eq!(status, ERROR);
    assert!(
        fmu.last_error()
            .contains("`tick`, a Clock variable; use fmi3SetClock"),
        "{}",
        fmu.last_error()
    );
    let mut fresh = Fmu3::new(false);
    fresh.initialize();
    let (status, _) = fresh.get_float64(&[1234]);
    assert_eq!(status, ERROR);
    assert!(
        fresh
            .last_error()
            .contains("fmi3GetFloat64: unknown value reference 1234"),
        "{}",
        fresh.last_error()
    );
    let mut f32s = [0f32];
    assert_eq!(
        f3::fmi3GetFloat32(fresh.c, std::ptr::null(), 0, f32s.as_mut_ptr(), 0),
        OK,
        "an empty call"
    );
    let pos = vr("pos.x");
    assert_eq!(f3::fmi3GetFloat32(fresh.c, &pos, 1, f32s.as_mut_ptr(), 1), ERROR);
    assert!(
        fresh.last_error().contains("`pos.x`, a Float64 variable"),
        "{}",
        fresh.last_error()
    );
    assert_fmi3_words(&fmu);
    assert_fmi3_words(&fresh);
}

#[test]
fn n_values_must_count_the_scalars() {
    let mut fmu = Fmu3::new(false);
    fmu.initialize();
    let vrs = [vr("pos.x"), vr("pos.y")];
    let values = [0.0; 3];
    assert_eq!(
        f3::fmi3SetFloat64(fmu.c, vrs.as_ptr(), 2, values.as_ptr(), 3),
        ERROR
    );
    assert!(fmu.last_error().contains("nValues = 3"), "{}", fmu.last_error());
}

#[test]
fn time_is_readable_and_not_settable() {
    let mut fmu = Fmu3::new(false);
    fmu.initialize();
    assert_eq!(fmu.do_step(H).status, OK);
    let (status, t) = fmu.get_float64(&[TIME_VR, vr("u.thrust")]);
    assert_eq!(status, OK);
    assert_eq!(t[0], H);
    assert!(t[1] > 0.0);
    assert_eq!(fmu.set_float64(&[TIME_VR], &[1.0]), ERROR);
    assert!(
        fmu.last_error().contains("`time` is the independent variable"),
        "{}",
        fmu.last_error()
    );
}

#[test]
fn enumerations_are_int64_and_refuse_what_is_no_item_in_the_fmi2_words() {
    let mut fmu = Fmu3::new(false);
    assert_eq!(fmu.enter(0.0, None), OK);
    let controller = vr("controller");
    assert_eq!(f3::fmi3SetInt64(fmu.c, &controller, 1, &2, 1), OK);
    for bad in [7i64, 1 << 40] {
        let mut other = Fmu3::new(false);
        assert_eq!(other.enter(0.0, None), OK);
        assert_eq!(f3::fmi3SetInt64(other.c, &controller, 1, &bad, 1), ERROR);
        let expected = format!(
            "fmi3SetInt64: `controller` = {bad} is not an item of ControllerKind: use one of 1 = funnel, 2 = \
             classical, 3 = baseline; nothing was stored"
        );
        assert_eq!(other.last_error(), expected);
    }
    assert!(fmu.exit() <= common::WARNING, "{}", fmu.last_error());
    let mut value = 0i64;
    assert_eq!(f3::fmi3GetInt64(fmu.c, &controller, 1, &mut value, 1), OK);
    assert_eq!(value, 2, "classical is in force");
}

#[test]
fn strings_and_booleans_round_trip() {
    let mut fmu = Fmu3::new(false);
    assert_eq!(fmu.enter(0.0, None), OK);
    let warn = vr("funnel.warn_on_violation");
    assert_eq!(f3::fmi3SetBoolean(fmu.c, &warn, 1, &0u8, 1), OK);
    let mut flag = 7u8;
    assert_eq!(f3::fmi3GetBoolean(fmu.c, &warn, 1, &mut flag, 1), OK);
    assert_eq!(flag, 0);
    let gains = vr("gains_file");
    let value = CString::new("").unwrap();
    let ptr = value.as_ptr();
    assert_eq!(f3::fmi3SetString(fmu.c, &gains, 1, &ptr, 1), OK);
    let mut out: *const c_char = std::ptr::null();
    assert_eq!(f3::fmi3GetString(fmu.c, &gains, 1, &mut out, 1), OK);
    // SAFETY: valid until the next call on the instance.
    assert_eq!(unsafe { std::ffi::CStr::from_ptr(out) }.to_str().unwrap(), "");
}

#[test]
fn a_restored_state_continues_bit_identically_directly_and_serialized() {
    let mut fmu = Fmu3::new(false);
    fmu.initialize();
    for k in 0..40 {
        assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(k)), OK);
        assert!(fmu.do_step(H).status <= common::WARNING);
    }
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    let t = fmu.time;
    let run = |fmu: &mut Fmu3| {
        (40..80)
            .map(|k| {
                assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(k)), OK);
                assert!(fmu.do_step(H).status <= common::WARNING, "{}", fmu.last_error());
                fmu.outputs()
            })
            .collect::<Vec<_>>()
    };
    let first = run(&mut fmu);
    assert_eq!(f3::fmi3SetFMUState(fmu.c, state), OK);
    fmu.time = t;
    assert_eq!(bits(&run(&mut fmu)), bits(&first));
    let (status, decoded) = fmu.deserialize(&blob);
    assert_eq!(status, OK);
    assert_eq!(f3::fmi3SetFMUState(fmu.c, decoded), OK);
    fmu.time = t;
    assert_eq!(bits(&run(&mut fmu)), bits(&first));
    let (status, _) = fmu.deserialize(&blob[..blob.len() - 1]);
    assert_eq!(status, ERROR);
    assert!(
        fmu.last_error().starts_with("fmi3DeserializeFMUState: the"),
        "{}",
        fmu.last_error()
    );
    fmu.free_state(state);
    fmu.free_state(decoded);
    assert_fmi3_words(&fmu);
}

#[test]
fn a_state_saved_in_event_mode_is_refused_by_an_instance_without_event_mode() {
    let mut events = Fmu3::new(true);
    events.initialize();
    let blob = events.serialize(events.get_state());
    let mut plain = Fmu3::new(false);
    plain.initialize();
    let (status, state) = plain.deserialize(&blob);
    assert_eq!(status, OK);
    assert_eq!(f3::fmi3SetFMUState(plain.c, state), ERROR);
    assert!(
        plain.last_error().contains("saved in eventMode"),
        "{}",
        plain.last_error()
    );
    plain.free_state(state);
}

#[test]
fn reset_returns_to_instantiated_with_every_start_value() {
    let mut fmu = Fmu3::new(true);
    fmu.initialize();
    assert_eq!(f3::fmi3Reset(fmu.c), OK);
    assert_eq!(fmu.state(), MachineState::Instantiated);
    fmu.initialize();
    assert_eq!(fmu.set_tick(), OK);
    let mut fresh = Fmu3::new(true);
    fresh.initialize();
    assert_eq!(fresh.set_tick(), OK);
    assert_eq!(bits(&[fmu.outputs()]), bits(&[fresh.outputs()]));
}

#[test]
fn illegal_calls_are_refused_naming_the_fmi3_state() {
    let mut fmu = Fmu3::new(true);
    fmu.initialize();
    assert_eq!(fmu.do_step(H).status, ERROR, "fmi3DoStep in Event Mode");
    assert_eq!(
        fmu.last_error(),
        "fmi3DoStep: illegal call sequence: not allowed in state eventMode"
    );
    let mut plain = Fmu3::new(false);
    plain.initialize();
    assert_eq!(f3::fmi3EnterEventMode(plain.c), ERROR);
    assert!(
        plain.last_error().contains("eventModeUsed = false"),
        "{}",
        plain.last_error()
    );
    let mut other = Fmu3::new(false);
    other.initialize();
    assert_eq!(f3::fmi3SetClock(other.c, &TICK_VR, 1, &1u8), ERROR);
    assert_eq!(
        other.last_error(),
        "fmi3SetClock: illegal call sequence: not allowed in state stepMode"
    );
    assert_fmi3_words(&fmu);
    assert_fmi3_words(&plain);
    assert_fmi3_words(&other);
}

#[test]
fn instantiation_checks_the_token_and_the_interface_type() {
    let log = Fmu3::instantiate(Some(FunnelMRAC::vars::guid()), false, true)
        .err()
        .expect("refused");
    assert!(
        log.iter().any(|r| r.message.contains("wrong instantiationToken")),
        "{log:?}"
    );
    assert!(Fmu3::instantiate(None, false, true).is_err());
    let name = CString::new("me").unwrap();
    let token = CString::new(dialect::instantiation_token()).unwrap();
    let me = f3::fmi3InstantiateModelExchange(
        name.as_ptr(),
        token.as_ptr(),
        std::ptr::null(),
        false,
        false,
        std::ptr::null_mut(),
        None,
    );
    assert!(me.is_null());
}

#[test]
fn debug_logging_names_the_declared_categories() {
    let fmu = Fmu3::new(false);
    let bad = CString::new("logNothing").unwrap();
    let ptr = bad.as_ptr();
    assert_eq!(f3::fmi3SetDebugLogging(fmu.c, true, 1, &ptr), ERROR);
    assert!(
        fmu.last_error().starts_with(
            "fmi3SetDebugLogging: unknown log category \"logNothing\"; the declared categories are logEvents"
        ),
        "{}",
        fmu.last_error()
    );
    let quiet = Fmu3::instantiate(Some(dialect::instantiation_token()), false, false).unwrap();
    assert_eq!(
        f3::fmi3EnterInitializationMode(quiet.c, false, 0.0, 0.0, false, 0.0),
        OK
    );
    assert!(
        quiet.log().is_empty(),
        "logEvents is off with loggingOn = false: {:?}",
        quiet.log()
    );
}

#[test]
fn the_tick_reports_its_constant_interval() {
    let mut fmu = Fmu3::new(true);
    fmu.initialize();
    let (mut interval, mut qualifier) = (0.0, -1);
    assert_eq!(
        f3::fmi3GetIntervalDecimal(fmu.c, &TICK_VR, 1, &mut interval, &mut qualifier),
        OK
    );
    assert_eq!((interval, qualifier), (H, 1));
    let (mut counter, mut resolution) = (0u64, 0u64);
    assert_eq!(
        f3::fmi3GetIntervalFraction(fmu.c, &TICK_VR, 1, &mut counter, &mut resolution, &mut qualifier),
        OK
    );
    assert_eq!((counter, resolution), (1, 200));
    assert_eq!(f3::fmi3SetIntervalDecimal(fmu.c, &TICK_VR, 1, &0.01), ERROR);
    assert_eq!(f3::fmi3GetClock(fmu.c, &TICK_VR, 1, &mut 0u8), ERROR);
    assert!(
        fmu.last_error().contains("is an input clock"),
        "{}",
        fmu.last_error()
    );
}

#[test]
fn model_exchange_functions_refuse_with_a_reason() {
    let fmu = Fmu3::new(false);
    assert_eq!(f3::fmi3SetTime(fmu.c, 1.0), ERROR);
    assert!(fmu
        .last_error()
        .contains("a Model Exchange function; this FMU is Co-Simulation only"));
}
