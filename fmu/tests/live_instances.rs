//! The live-instance counter (`FunnelMRAC::unload::LIVE_INSTANCES`), which keeps the globals at dlclose and at
//! exit while an instance lives: both interfaces count every instance they hand out until it is freed, and
//! nothing they refuse. One test in a binary of its own, so that no other test's instances move the counter.
mod common;

use std::ffi::{c_void, CString};
use std::sync::atomic::Ordering;
use std::sync::Mutex;

use common::fmi3::{capture, Fmu3, Log};
use common::Fmu;
use FunnelMRAC::dialect;
use FunnelMRAC::fmi3 as f3;
use FunnelMRAC::unload::LIVE_INSTANCES;

fn live() -> usize {
    LIVE_INSTANCES.load(Ordering::SeqCst)
}

#[test]
fn each_interface_counts_its_instances_until_they_are_freed() {
    assert_eq!(live(), 0);
    let two = Fmu::new();
    let three = Fmu3::new(true);
    let plain = Fmu3::new(false);
    assert_eq!(live(), 3);

    // Refusals hand out nothing, and their reasons still reach the logger (queued, delivered on return).
    let wrong = Fmu3::instantiate(Some("not our token"), false, true)
        .err()
        .expect("refused");
    assert!(
        wrong
            .iter()
            .any(|r| r.message.contains("wrong instantiationToken")),
        "{wrong:?}"
    );
    assert!(Fmu::instantiate("not our GUID", true).is_err());
    let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
    let (name, token) = (
        CString::new("me").unwrap(),
        CString::new(dialect::instantiation_token()).unwrap(),
    );
    let me = f3::fmi3InstantiateModelExchange(
        name.as_ptr(),
        token.as_ptr(),
        std::ptr::null(),
        false,
        false,
        &*log as *const Log as *mut c_void,
        Some(capture),
    );
    assert!(me.is_null());
    let refusal = log.lock().unwrap().clone();
    assert!(
        refusal.len() == 1 && refusal[0].message.contains("Co-Simulation only"),
        "{refusal:?}"
    );
    assert_eq!(live(), 3);

    drop(three); // fmi3FreeInstance
    assert_eq!(live(), 2);
    drop(two); // fmi2FreeInstance
    assert_eq!(live(), 1);
    drop(plain);
    assert_eq!(live(), 0);
}
