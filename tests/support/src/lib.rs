//! Shared by the core's closed-loop tests (`tests/x8_closed_loop.rs`), the criterion bench
//! (`bench/criterion/core_step.rs`) and the C-ABI bench (`bench/c-abi`): one rigid-body X8 and one recorded
//! flight, so that every benchmark times the same ticks and every test flies the same vehicle.
pub mod flight;
mod rigid_x8;

pub use rigid_x8::RigidX8;
