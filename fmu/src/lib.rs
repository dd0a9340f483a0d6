//! FMI 2.0 Co-Simulation FMU of the funnel MRAC controller (`FunnelMRAC`). What it does is documented in
//! fmu/README.md; the modules:
//!
//! * [`table`], [`vars`]: the variable table (data) and its vocabulary; it drives get/set, the
//!   modelDescription, the docs and the GUID;
//! * [`model`], [`access`], [`values`], [`flat`]: one instance as safe Rust (state machine, stepping,
//!   get/set, snapshots; the stored values; the flat Real buffers);
//! * [`resources`]: resource location, gains and mission files, core errors in the FMU's terms;
//! * [`airframe`]: the airframe built in (motor count, default airframe and gains files);
//! * [`logging`]: fmi2Status, failures and the category-filtered logger;
//! * [`ffi`], [`abi`]: the 34 exported `fmi2*` functions and their C side, the only places with `unsafe`;
//! * [`unload`]: lazily built globals, released at dlclose;
//! * [`clock`]: communication time against the controller's tick (tolerance, sub-ticks, the longest step);
//! * [`machine`]: the FMI state machine; [`snapshot`]: the serialized FMU state format;
//! * [`uri`]: `file:` URIs.
//!
//! The modelDescription renderer, the docs generator and the packager are build-time tools over the same
//! table, in their own crate (fmu/tools, `funnel-mrac-fmu-tools`).
// The crate name is fixed by FMI: the library must be called <modelIdentifier>.so.
#![allow(non_snake_case)]

pub mod abi;
pub mod access;
pub mod airframe;
pub mod clock;
pub mod ffi;
pub mod flat;
pub mod logging;
pub mod machine;
pub mod model;
pub mod resources;
pub mod snapshot;
pub mod table;
pub mod unload;
pub mod uri;
pub mod values;
pub mod vars;
