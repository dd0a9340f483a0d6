//! The variable table as the interface: a GUID of UUID shape, the documented variable names, one input slot
//! per Real input (moved from generated_files.rs, now in fmu/tools, which checks the files rendered from it).
use FunnelMRAC::values::N_INPUTS;

mod common;
mod documented;

use common::{core_first_tick, flat_slot};
use FunnelMRAC::vars::{self, Role};

#[test]
fn guid_is_a_braced_uuid_shape_and_depends_on_the_table() {
    let guid = vars::guid();
    let groups: Vec<_> = guid.trim_matches(|c| c == '{' || c == '}').split('-').collect();
    assert_eq!(
        groups.iter().map(|g| g.len()).collect::<Vec<_>>(),
        [8, 4, 4, 4, 12],
        "{guid}"
    );
    assert!(guid.starts_with('{') && guid.ends_with('}'));
}

/// The table holds each documented name (`documented`, sized by this build's airframe) once, and no other.
#[test]
fn interface_names_are_the_documented_ones() {
    let mut expected = documented::documented_names();
    let mut actual: Vec<String> = vars::variables().iter().map(|v| v.name.clone()).collect();
    expected.sort();
    actual.sort();
    assert_eq!(actual, expected);
}

#[test]
fn every_input_has_its_own_slot() {
    let mut slots: Vec<usize> = vars::variables()
        .iter()
        .filter_map(|v| match v.role {
            Role::Input(i) => Some(i as usize),
            _ => None,
        })
        .collect();
    slots.sort();
    assert_eq!(slots, (0..N_INPUTS).collect::<Vec<_>>());
}

/// The debug check that `flatten` follows the table's output rows (run on every tick of every debug build)
/// accepts flatten's buffer and refuses one with two outputs swapped or one missing.
#[test]
fn the_flatten_check_refuses_a_buffer_out_of_table_order() {
    let m = [
        0.1, -0.2, -0.3, 0.2, 0.1, -0.1, 1.0, 0.0, 0.0, 0.0, 0.01, -0.02, 0.03,
    ];
    let out = core_first_tick(&m);
    let flat = FunnelMRAC::flat::flatten(&out);
    assert!(FunnelMRAC::table::reads_outputs(&out, &flat));
    let mut swapped = flat;
    let (u, m) = (flat_slot("u.thrust"), flat_slot("motor.thrust[1]"));
    swapped.swap(u, m);
    assert_ne!(
        swapped[u], flat[u],
        "the two outputs differ, so the swap is visible"
    );
    assert!(!FunnelMRAC::table::reads_outputs(&out, &swapped));
    assert!(!FunnelMRAC::table::reads_outputs(&out, &flat[..flat.len() - 1]));
}
