//! The few facts of `modelDescription.xml` the harness needs: GUID, model identifier, and every variable's
//! value reference, causality and type (with the items of enumeration types).
use std::collections::HashMap;
use std::fmt;
use std::path::Path;

/// The FMI 2.0 base type of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: String,
    pub base_type: BaseType,
    /// Item name → value, for enumerations.
    pub items: HashMap<String, i32>,
}

#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub guid: String,
    pub model_identifier: String,
    pub variables: Vec<Variable>,
}

#[derive(Debug)]
pub struct Error(pub String);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

impl ModelDescription {
    pub fn from_file(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            Error(format!(
                "cannot read {}: {e}; pass --fmu-dir <the extracted FMU> (run `make fmu`)",
                path.display()
            ))
        })?;
        Self::parse(&text).map_err(|e| Error(format!("{}: {e}", path.display())))
    }

    pub fn parse(text: &str) -> Result<Self, Error> {
        let text = without_comments(text);
        let doc = roxmltree::Document::parse(&text).map_err(|e| Error(format!("not XML: {e}")))?;
        let root = doc.root_element();
        let attr = |node: roxmltree::Node, name: &str| -> Result<String, Error> {
            node.attribute(name)
                .map(str::to_owned)
                .ok_or_else(|| Error(format!("<{}> has no `{name}` attribute", node.tag_name().name())))
        };
        let guid = attr(root, "guid")?;
        let co_simulation = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .ok_or_else(|| Error("no <CoSimulation> element: not a Co-Simulation FMU".into()))?;
        let model_identifier = attr(co_simulation, "modelIdentifier")?;

        let mut enum_types: HashMap<String, HashMap<String, i32>> = HashMap::new();
        for simple in root.descendants().filter(|n| n.has_tag_name("SimpleType")) {
            if let Some(e) = simple.children().find(|n| n.has_tag_name("Enumeration")) {
                let mut items = HashMap::new();
                for item in e.children().filter(|n| n.has_tag_name("Item")) {
                    let value = attr(item, "value")?;
                    let value = value
                        .parse()
                        .map_err(|_| Error(format!("enumeration item value `{value}` is not an integer")))?;
                    items.insert(attr(item, "name")?, value);
                }
                enum_types.insert(attr(simple, "name")?, items);
            }
        }

        let mut variables = Vec::new();
        for sv in root.descendants().filter(|n| n.has_tag_name("ScalarVariable")) {
            let name = attr(sv, "name")?;
            let vr = attr(sv, "valueReference")?;
            let value_reference = vr
                .parse()
                .map_err(|_| Error(format!("variable `{name}`: valueReference `{vr}` is not a u32")))?;
            let type_node = sv
                .children()
                .find(|n| n.is_element())
                .ok_or_else(|| Error(format!("variable `{name}` has no type element")))?;
            let base_type = match type_node.tag_name().name() {
                "Real" => BaseType::Real,
                "Integer" => BaseType::Integer,
                "Boolean" => BaseType::Boolean,
                "String" => BaseType::String,
                "Enumeration" => BaseType::Enumeration,
                other => return Err(Error(format!("variable `{name}` has unknown type <{other}>"))),
            };
            let items = type_node
                .attribute("declaredType")
                .and_then(|t| enum_types.get(t))
                .cloned()
                .unwrap_or_default();
            variables.push(Variable {
                name,
                value_reference,
                causality: sv.attribute("causality").unwrap_or("local").to_owned(),
                base_type,
                items,
            });
        }
        Ok(Self {
            guid,
            model_identifier,
            variables,
        })
    }

    pub fn variable(&self, name: &str) -> Result<&Variable, Error> {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| Error(format!("the FMU declares no variable `{name}`")))
    }

    /// Value references of `names`, in order, each required to be a Real.
    pub fn real_refs(&self, names: &[&str]) -> Result<Vec<u32>, Error> {
        names
            .iter()
            .map(|n| {
                let v = self.variable(n)?;
                if v.base_type == BaseType::Real {
                    Ok(v.value_reference)
                } else {
                    Err(Error(format!(
                        "variable `{n}` is {:?}, expected Real",
                        v.base_type
                    )))
                }
            })
            .collect()
    }

    /// Every output of the given base types, in declaration order (as the master logs them).
    pub fn outputs(&self, types: &[BaseType]) -> Vec<&Variable> {
        self.variables
            .iter()
            .filter(|v| v.causality == "output" && types.contains(&v.base_type))
            .collect()
    }
}

/// The text with every `<!-- … -->` removed. Comments carry nothing the harness reads, and a comment with
/// `--` inside (not well-formed XML 1.0, but accepted by libxml2 and hence by fmpy) must not stop a benchmark.
fn without_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("<!--") {
        out.push_str(&rest[..start]);
        match rest[start + 4..].find("-->") {
            Some(end) => rest = &rest[start + 4 + end + 3..],
            None => {
                rest = "";
                break;
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{abc}">
  <CoSimulation modelIdentifier="FunnelMRAC"/>
  <TypeDefinitions>
    <SimpleType name="Kind"><Enumeration><Item name="funnel" value="1"/><Item name="classical" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="pos.x" valueReference="3" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="controller" valueReference="100" causality="parameter" variability="fixed"><Enumeration declaredType="Kind" start="1"/></ScalarVariable>
    <ScalarVariable name="funnel.case" valueReference="7" causality="output"><Integer/></ScalarVariable>
    <ScalarVariable name="motor.thrust[1]" valueReference="9" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn reads_guid_identifier_variables_and_enumeration_items() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.guid, "{abc}");
        assert_eq!(md.model_identifier, "FunnelMRAC");
        assert_eq!(md.real_refs(&["pos.x", "motor.thrust[1]"]).unwrap(), vec![3, 9]);
        let kind = md.variable("controller").unwrap();
        assert_eq!(kind.base_type, BaseType::Enumeration);
        assert_eq!(kind.items["classical"], 2);
        let ints: Vec<_> = md
            .outputs(&[BaseType::Integer])
            .iter()
            .map(|v| v.value_reference)
            .collect();
        assert_eq!(ints, vec![7]);
    }

    #[test]
    fn ignores_comments_even_with_double_hyphens() {
        let xml = XML.replacen(
            "<CoSimulation",
            "<!-- made by `cargo run --bin x` --><CoSimulation",
            1,
        );
        assert_eq!(
            ModelDescription::parse(&xml).unwrap().model_identifier,
            "FunnelMRAC"
        );
    }

    #[test]
    fn names_the_missing_or_mistyped_variable() {
        let md = ModelDescription::parse(XML).unwrap();
        assert!(md.real_refs(&["vel.x"]).unwrap_err().0.contains("`vel.x`"));
        assert!(md
            .real_refs(&["funnel.case"])
            .unwrap_err()
            .0
            .contains("expected Real"));
        assert!(ModelDescription::parse("<fmiModelDescription guid='g'/>")
            .unwrap_err()
            .0
            .contains("CoSimulation"));
    }
}
