//! FMU state: get/set and (de)serialization continue bit-identically; bad blobs are refused, never trusted.
mod common;

use common::*;
use FunnelMRAC::ffi;
use FunnelMRAC::machine::MachineState;
use FunnelMRAC::snapshot::{FORMAT_VERSION, MAGIC};

/// An instance 60 ticks into a run with a non-default parameter.
fn warmed_up() -> Fmu {
    let mut fmu = Fmu::new();
    fmu.initialize(|f| {
        assert_eq!(f.set_real("funnel.diameter0", 0.3), OK);
    });
    fmu.run(0, 60);
    fmu
}

#[test]
fn get_and_set_fmu_state_continue_bit_identically() {
    let mut fmu = warmed_up();
    let at_save = fmu.outputs();
    let state = fmu.get_state();
    let t = fmu.time;
    let first = fmu.run(60, 200);
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, state), OK);
    assert_eq!(
        bits(&[fmu.outputs()]),
        bits(&[at_save]),
        "outputs right after fmi2SetFMUstate"
    );
    fmu.time = t;
    let again = fmu.run(60, 200);
    assert_eq!(bits(&first), bits(&again));
    // A second GetFMUstate into the same handle overwrites it in place.
    let mut same = state;
    assert_eq!(ffi::fmi2GetFMUstate(fmu.c, &mut same), OK);
    assert_eq!(same, state);
    let t = fmu.time;
    let third = fmu.run(260, 20);
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, state), OK);
    fmu.time = t;
    assert_eq!(bits(&third), bits(&fmu.run(260, 20)));
    fmu.free_state(state);
}

#[test]
fn serialized_state_continues_bit_identically_here_and_in_a_fresh_instance() {
    let mut fmu = warmed_up();
    let at_save = fmu.outputs();
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    fmu.free_state(state);
    let t = fmu.time;
    let first = fmu.run(60, 200);

    let (status, restored) = fmu.deserialize(&blob);
    assert_eq!(status, OK, "{}", fmu.last_error());
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, restored), OK);
    fmu.free_state(restored);
    fmu.time = t;
    assert_eq!(bits(&first), bits(&fmu.run(60, 200)));

    // Another instance, never initialized: the state brings parameters, time and state machine along.
    let mut other = Fmu::new();
    let (status, restored) = other.deserialize(&blob);
    assert_eq!(status, OK);
    assert_eq!(ffi::fmi2SetFMUstate(other.c, restored), OK);
    other.free_state(restored);
    // And one with a different history, which the restore overwrites completely.
    let mut busy = Fmu::new();
    busy.initialize(|_| {});
    busy.run(0, 7);
    let (status, restored) = busy.deserialize(&blob);
    assert_eq!(status, OK);
    assert_eq!(ffi::fmi2SetFMUstate(busy.c, restored), OK);
    busy.free_state(restored);
    assert_eq!(
        bits(&[busy.outputs()]),
        bits(&[at_save]),
        "outputs right after the restore"
    );
    busy.time = t;
    assert_eq!(
        bits(&first),
        bits(&busy.run(60, 200)),
        "deserialized into an instance with a history"
    );
    assert_eq!(other.state(), MachineState::StepComplete);
    assert_eq!(other.get_real("funnel.diameter0"), 0.3);
    other.time = t;
    assert_eq!(bits(&first), bits(&other.run(60, 200)));
}

#[test]
fn a_saved_state_recovers_an_instance_from_the_error_state() {
    let mut fmu = warmed_up();
    let state = fmu.get_state();
    let t = fmu.time;
    let expected = fmu.run(60, 30);
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, state), OK);
    fmu.time = t;
    assert_eq!(fmu.set_real("pos.x", f64::NAN), ERROR);
    assert_eq!(fmu.state(), MachineState::Error);
    assert_eq!(
        ffi::fmi2SetFMUstate(fmu.c, state),
        OK,
        "FMI 2.0.5 §2.1.3: restore after an error"
    );
    assert_eq!(fmu.state(), MachineState::StepComplete);
    assert_eq!(bits(&expected), bits(&fmu.run(60, 30)));
    fmu.free_state(state);
}

#[test]
fn the_funnel_warning_latch_is_part_of_the_state() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    let before = fmu.get_state();
    let count = |f: &Fmu| f.messages(WARNING).len();
    fmu.run(0, 400);
    assert_eq!(count(&fmu), 1, "the open-loop run violates the funnel once");
    let after = fmu.get_state();
    let t_after = fmu.time;
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, before), OK);
    fmu.time = 0.0;
    fmu.run(0, 400);
    assert_eq!(
        count(&fmu),
        2,
        "restored to before the violation: it is reported again"
    );
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, after), OK);
    fmu.time = t_after;
    fmu.run(400, 50);
    assert_eq!(count(&fmu), 2, "restored to after the violation: no repeat");
    fmu.free_state(before);
    fmu.free_state(after);
}

#[test]
fn every_corrupted_or_truncated_blob_is_refused() {
    let fmu = warmed_up();
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    fmu.free_state(state);
    let header = state_header_len();
    assert!(blob.len() > header);

    // Every byte of the header and a stride through the payload, each flipped.
    let positions = (0..header).chain((header..blob.len()).step_by(13));
    for i in positions {
        let mut bad = blob.clone();
        bad[i] ^= 0x5a;
        let (status, st) = fmu.deserialize(&bad);
        assert_eq!(status, ERROR, "a flipped byte at offset {i} was accepted");
        assert!(st.is_null());
        assert!(fmu.last_error().contains("rejected"), "{}", fmu.last_error());
        assert_eq!(ffi::fmi2Reset(fmu.c), OK);
    }
    for len in (0..header + 8).chain((header..blob.len()).step_by(97)) {
        let (status, _) = fmu.deserialize(&blob[..len]);
        assert_eq!(status, ERROR, "a blob truncated to {len} bytes was accepted");
        assert_eq!(ffi::fmi2Reset(fmu.c), OK);
    }
    // The messages say where the blob ends: inside the format version, and right after the header.
    assert_eq!(fmu.deserialize(&blob[..10]).0, ERROR);
    let error = fmu.last_error();
    assert!(
        error.contains("10 bytes end before the format version (needs 4 bytes at offset 8)"),
        "{error}"
    );
    assert_eq!(ffi::fmi2Reset(fmu.c), OK);
    assert_eq!(fmu.deserialize(&blob[..header]).0, ERROR);
    let error = fmu.last_error();
    let announced = blob.len() - header;
    assert!(
        error.contains(&format!("announces {announced} payload bytes but 0 follow")),
        "{error}"
    );
    assert_eq!(ffi::fmi2Reset(fmu.c), OK);
    let mut padded = blob.clone();
    padded.push(0);
    assert_eq!(fmu.deserialize(&padded).0, ERROR);
    assert!(fmu.last_error().contains("follow"), "{}", fmu.last_error());
}

#[test]
fn specific_blob_defects_are_named() {
    let fmu = warmed_up();
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    let guid_at = MAGIC.len() + 4 + 2;
    let payload_at = state_header_len();
    let check = |bytes: &[u8], needle: &str| {
        assert_eq!(fmu.deserialize(bytes).0, ERROR);
        let msg = fmu.last_error();
        assert!(msg.contains(needle), "expected {needle:?} in {msg}");
        assert_eq!(ffi::fmi2Reset(fmu.c), OK);
    };
    let mut b = blob.clone();
    b[0] = b'X';
    check(&b, "wrong magic");
    let mut b = blob.clone();
    b[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    check(&b, "format version");
    let mut b = blob.clone();
    b[guid_at + 1] = if b[guid_at + 1] == b'0' { b'1' } else { b'0' };
    check(&b, "another FMU");
    let mut b = blob.clone();
    b[payload_at + 3] ^= 1;
    check(&b, "checksum");
    // A payload with a valid checksum that is not a state: decoding fails cleanly.
    let mut b = blob[..payload_at - 12].to_vec();
    let garbage: Vec<u8> = (0..500u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    b.extend_from_slice(&(garbage.len() as u64).to_le_bytes());
    b.extend_from_slice(&crc32fast::hash(&garbage).to_le_bytes());
    b.extend_from_slice(&garbage);
    check(&b, "does not decode");

    // The serialization buffer must have exactly the announced size.
    let mut small = vec![0u8; blob.len() - 1];
    assert_eq!(
        ffi::fmi2SerializeFMUstate(fmu.c, state, small.as_mut_ptr(), small.len()),
        ERROR
    );
    assert!(fmu.last_error().contains("exactly"));
    assert_eq!(ffi::fmi2Reset(fmu.c), OK);
    fmu.free_state(state);
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, std::ptr::null_mut()), ERROR);
}

/// From tests/python/test_fmu_state.py: fmi2GetFMUstate into a state it returned updates that state; the
/// same state can be set twice; serializing is deterministic.
#[test]
fn a_reused_state_holds_the_new_content_and_serializing_is_deterministic() {
    let mut fmu = warmed_up();
    let state = fmu.get_state();
    fmu.run(60, 40);
    let mut reused = state;
    assert_eq!(ffi::fmi2GetFMUstate(fmu.c, &mut reused), OK);
    assert_eq!(reused, state, "updated in place");
    let t = fmu.time;
    let expected = fmu.run(100, 30);
    for _ in 0..2 {
        assert_eq!(ffi::fmi2SetFMUstate(fmu.c, state), OK);
        fmu.time = t;
        assert_eq!(
            bits(&expected),
            bits(&fmu.run(100, 30)),
            "the reused state is the later one"
        );
    }
    let blob = fmu.serialize(state);
    let (status, again) = fmu.deserialize(&blob);
    assert_eq!(status, OK);
    assert_eq!(fmu.serialize(again), blob, "the same state gives the same bytes");
    fmu.free_state(again);
    fmu.free_state(state);
    assert!(fmu.messages(ERROR).is_empty(), "{:?}", fmu.log());
}

/// From tests/python/test_fmu_state.py: a classical, 2.5 kg state restored into a funnel instance and into
/// an instantiated one flies as the classical 2.5 kg controller: the configuration travels with the state.
#[test]
fn a_restored_state_carries_its_configuration() {
    let mut source = Fmu::new();
    source.initialize(|f| {
        assert_eq!(f.set_integer("controller", 2), OK);
        assert_eq!(f.set_real("vehicle.mass", 2.5), OK);
    });
    source.run(0, 50);
    let state = source.get_state();
    let blob = source.serialize(state);
    source.free_state(state);
    let expected = source.run(50, 50);
    let mut configured = Fmu::new();
    configured.initialize(|_| {});
    let fresh = Fmu::new();
    for mut target in [configured, fresh] {
        let (status, restored) = target.deserialize(&blob);
        assert_eq!(status, OK);
        assert_eq!(
            ffi::fmi2SetFMUstate(target.c, restored),
            OK,
            "{}",
            target.last_error()
        );
        target.free_state(restored);
        target.time = source.time - 50.0 * H;
        assert_eq!(bits(&expected), bits(&target.run(50, 50)));
        assert_eq!(target.get_real("vehicle.mass"), 2.5);
        assert_eq!(target.get_integer("controller"), 2);
    }
}

/// From tests/python/test_fmu_state.py: truncated, flipped, padded and whole-blob forgeries are refused
/// with a logged error, and the instance then restores a good blob and continues bit-identically.
#[test]
fn forged_blobs_are_refused_and_a_good_one_still_restores() {
    let mut fmu = warmed_up();
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    fmu.free_state(state);
    let t = fmu.time;
    let expected = fmu.run(60, 20);
    let n = blob.len();
    let mut header_ff = blob.clone();
    header_ff[..16].fill(0xff);
    // A fixed xorshift sequence: reproducible "random bytes".
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let random: Vec<u8> = (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    let mut cases = vec![
        ("header set to 0xFF".to_string(), header_ff),
        ("random bytes".to_string(), random),
        ("all zeros".to_string(), vec![0; n]),
        (
            "trailing garbage".to_string(),
            [blob.clone(), vec![0; 8]].concat(),
        ),
    ];
    for k in [0, 1, 8, n / 2, n - 1] {
        cases.push((format!("truncated to {k} bytes"), blob[..k].to_vec()));
    }
    for at in [0, 4, 8, 16, n / 2, n - 1] {
        let mut flipped = blob.clone();
        flipped[at] ^= 0xa5;
        cases.push((format!("byte {at} flipped"), flipped));
    }
    for (label, bad) in cases {
        fmu.clear_log();
        let (status, st) = fmu.deserialize(&bad);
        assert_eq!(status, ERROR, "{label}");
        assert!(
            st.is_null() && !fmu.messages(ERROR).is_empty(),
            "{label}: refused without a log message"
        );
        assert_eq!(ffi::fmi2Reset(fmu.c), OK);
        let (status, good) = fmu.deserialize(&blob);
        assert_eq!(status, OK);
        assert_eq!(ffi::fmi2SetFMUstate(fmu.c, good), OK);
        fmu.free_state(good);
        fmu.time = t;
        assert_eq!(
            bits(&expected),
            bits(&fmu.run(60, 20)),
            "{label}: no bit-identical continuation"
        );
    }
}

/// A state saved before the controller was configured (instantiated, with a parameter set) restores into a
/// flown instance: back to instantiated with that parameter, and it initializes and flies as a fresh one.
#[test]
fn a_state_saved_before_configuration_restores() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.set_real("vehicle.mass", 2.5), OK);
    let early = fmu.get_state();
    fmu.initialize(|_| {});
    fmu.run(0, 5);
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, early), OK, "{}", fmu.last_error());
    fmu.free_state(early);
    assert_eq!(fmu.state(), MachineState::Instantiated);
    fmu.time = 0.0;
    fmu.initialize(|_| {});
    assert_eq!(fmu.get_real("vehicle.mass"), 2.5);
    let mut fresh = Fmu::new();
    fresh.initialize(|f| assert_eq!(f.set_real("vehicle.mass", 2.5), OK));
    assert_eq!(bits(&fmu.run(0, 5)), bits(&fresh.run(0, 5)));
}
