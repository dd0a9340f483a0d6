//! FMI 2.0 Co-Simulation FMU of the funnel MRAC controller (`FunnelMRAC`).
//!
//! * [`vars`]: the variable table that drives get/set, the modelDescription, the docs and the GUID;
//! * [`model`]: one instance as safe Rust (parameters, configuration, controller, state machine);
//! * [`ffi`]: the 34 exported `fmi2*` functions, the only place with `unsafe`;
//! * [`snapshot`]: the serialized FMU state format;
//! * [`model_description`], [`docs`]: generators for modelDescription.xml, README and index.html.
// The crate name is fixed by FMI: the library must be called <modelIdentifier>.so.
#![allow(non_snake_case)]

pub mod docs;
pub mod ffi;
pub mod machine;
pub mod model;
pub mod model_description;
pub mod package;
pub mod snapshot;
pub mod uri;
pub mod vars;
