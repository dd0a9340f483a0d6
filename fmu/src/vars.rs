//! The variable table as the rest of the crate (and the tools) see it: the vocabulary, the rows, the
//! lookups by name and role, and the GUID hashed from them.
use crate::global::Global;

pub use crate::table::variables;
pub use crate::vocabulary::*;

pub fn by_name(name: &str) -> Option<&'static Var> {
    variables().iter().find(|v| v.name == name)
}

pub fn by_role(role: Role) -> &'static Var {
    variables()
        .iter()
        .find(|v| v.role == role)
        .expect("every role has a row in the table")
}

/// Everything the GUID must change with: the identity, the capabilities, the enumerations and every
/// row's interface attributes, one per line.
fn interface_text() -> String {
    let mut lines = vec![MODEL_IDENTIFIER.to_string(), VERSION.to_string()];
    // The X8's interface predates the airframe files; any other airframe's name is part of its identity.
    if crate::airframe::NAME != "x8" {
        lines.push(format!("airframe={}", crate::airframe::NAME));
    }
    lines.extend(CAPABILITIES.iter().map(|(flag, on)| format!("{flag}={on}")));
    for ty in ENUM_TYPES {
        lines.push(format!("{}: {}", ty.name, ty.listing()));
    }
    lines.extend(variables().iter().map(|v| {
        let initial = v.initial.map(|i| i.to_string()).unwrap_or_default();
        let unit = v.unit.map_or("", <&str>::from);
        let (vr, ty, c, var) = (v.vr, v.ty, v.causality, v.variability);
        format!(
            "{}|{vr}|{ty}|{c}|{var}|{initial}|{unit}|{:?}|{:?}",
            v.name, v.start, v.range
        )
    }));
    lines.join("\n")
}

/// The GUID written into the modelDescription and checked by fmi2Instantiate: a name-based (v5) UUID
/// of the interface, so that the binary and the XML cannot disagree.
pub(crate) static GUID: Global<String> = Global::new();

pub fn guid() -> &'static str {
    GUID.get_or_init(|| {
        let id = uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_OID, interface_text().as_bytes());
        format!("{{{id}}}")
    })
}
