//! Shared by the core's closed-loop tests (`tests/x8_closed_loop.rs`, `tests/airframe_closed_loop.rs`,
//! `tests/latency_closed_loop.rs`), the criterion bench (`bench/criterion/core_step.rs`) and the C-ABI bench
//! (`bench/c-abi`): one rigid-body plant built from any airframe file, one recorded X8 flight, and the X8 in a loop
//! with latency, so that every benchmark times the same ticks and every test flies the same vehicle.
pub mod delayed;
pub mod flight;
mod rigid_body;

pub use rigid_body::RigidBody;
