//! FMI 2.0 and FMI 3.0 Co-Simulation FMU of the funnel MRAC controller (`FunnelMRAC`): one library exports
//! both. What it does is documented in fmu/README.md; the modules:
//!
//! * [`vocabulary`], [`table`], [`vars`]: the variable table's vocabulary, the table (data), and the
//!   lookups and GUID over it; it drives get/set, the modelDescription, the docs and the GUID;
//! * [`model`], [`access`], [`values`], [`flat`]: one instance as safe Rust (state machine, stepping,
//!   get/set, snapshots; the stored values; the flat Real buffers);
//! * [`resources`]: resource location, gains and mission files, core errors in the FMU's terms;
//! * [`airframe`]: the airframe built in (motor count, default airframe and gains files);
//! * [`logging`]: fmi2Status, failures and the category-filtered logger;
//! * [`ffi`], [`fmi3`], [`abi`]: the 34 exported `fmi2*` functions, the exported `fmi3*` functions, and their
//!   shared C side: the only places with `unsafe` (with the globals' release);
//! * [`dialect`]: what FMI 3.0 adds to the one interface (`time`, the clock `tick`, its names and token);
//! * [`global`], [`unload`]: lazily built globals, released at dlclose;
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
pub mod dialect;
pub mod ffi;
pub mod flat;
pub mod fmi3;
pub mod global;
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
pub mod vocabulary;
