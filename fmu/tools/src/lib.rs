//! Build-time tooling of the FunnelMRAC FMU, apart from the runtime library it describes: the
//! modelDescription.xml renderer, the docs generator (fmu/README.md's interface section, the FMU's
//! documentation/index.html) and the packager. Each reads the one variable table of the runtime crate
//! (`FunnelMRAC::table`), so the XML, the docs and get/set cannot disagree.
pub mod docs;
pub mod model_description;
pub mod package;
