//! Reading an FMU's `modelDescription.xml` (FMI 2.0 or 3.0) with quick-xml: what the
//! importer needs of it.
//!
//! FMI 2.0 lists `<ScalarVariable>` elements with a type child (`<Real>`, `<Integer>`,
//! ...); FMI 3.0 names the variable's element after its type (`<Float64>`, `<Int64>`,
//! `<Enumeration>`, ...), with the unit and start as attributes (a string's start as a
//! `<Start value=.../>` child). Both read into the same [`ScalarVariable`].

use std::path::Path;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use crate::error::FmuError;

/// The type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    /// `Real` (FMI 2.0) or `Float64` (FMI 3.0).
    Real,
    /// `Integer` (FMI 2.0) or `Int32` (FMI 3.0).
    Integer,
    /// `Int64` (FMI 3.0).
    Int64,
    /// `Enumeration` (set and read as an integer; an Int64 in FMI 3.0).
    Enumeration,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
    /// An FMI 3.0 type the importer does not read or write (Float32, the 8- and 16-bit
    /// and unsigned integers, Binary, Clock).
    Unsupported,
}

/// One `ScalarVariable`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// Name.
    pub name: String,
    /// Value reference (per type).
    pub value_ref: u32,
    /// `causality` (default `local`).
    pub causality: String,
    /// `variability` (default `continuous`).
    pub variability: String,
    /// Type.
    pub var_type: VarType,
    /// The type's element name as written (`Real`, `Int32`, `Float32`, ...).
    pub type_name: String,
    /// Unit of a real, if declared.
    pub unit: String,
    /// Start value as written.
    pub start: Option<String>,
    /// Description.
    pub description: String,
}

/// What the importer reads from `modelDescription.xml`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion`.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid` (FMI 2.0) or `instantiationToken` (FMI 3.0).
    pub guid: String,
    /// `generationTool`.
    pub generation_tool: String,
    /// The co-simulation `modelIdentifier`, if the FMU offers co-simulation.
    pub co_simulation: Option<String>,
    /// Whether the FMU offers model exchange.
    pub model_exchange: bool,
    /// `canGetAndSetFMUstate` (FMI 3.0: `canGetAndSetFMUState`).
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUstate` (FMI 3.0: `canSerializeFMUState`).
    pub can_serialize_state: bool,
    /// `canInterpolateInputs` (FMI 2.0; FMI 3.0 has no input derivatives).
    pub can_interpolate_inputs: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_step: bool,
    /// The variables, in `ModelVariables` order.
    pub variables: Vec<ScalarVariable>,
}

fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

fn attrs(e: &BytesStart, text: &str, pos: usize, path: &Path) -> Result<Vec<(String, String)>, FmuError> {
    let mut v = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| FmuError::InvalidModelDescription {
            path: path.to_path_buf(),
            line: Some(line_of(text, pos)),
            message: err.to_string(),
        })?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a
            .unescape_value()
            .map_err(|err| FmuError::InvalidModelDescription {
                path: path.to_path_buf(),
                line: Some(line_of(text, pos)),
                message: err.to_string(),
            })?
            .into_owned();
        v.push((key, value));
    }
    Ok(v)
}

fn get<'a>(a: &'a [(String, String)], k: &str) -> Option<&'a str> {
    a.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str())
}

fn flag(a: &[(String, String)], k: &str) -> bool {
    matches!(get(a, k), Some("true") | Some("1"))
}

impl ModelDescription {
    /// Parses the text of a `modelDescription.xml`; `path` names the FMU in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, FmuError> {
        let mut reader = Reader::from_str(text);
        reader.config_mut().check_end_names = true;
        let mut md = ModelDescription::default();
        let mut root_seen = false;
        let mut in_variable: Option<ScalarVariable> = None;
        let mut depth = 0usize;
        // The depth-1 element we are in (ModelVariables, UnitDefinitions, ...).
        let mut section = String::new();
        loop {
            let pos = reader.buffer_position() as usize;
            let ev = reader.read_event().map_err(|e| FmuError::InvalidModelDescription {
                path: path.to_path_buf(),
                line: Some(line_of(text, reader.error_position() as usize)),
                message: e.to_string(),
            })?;
            let (e, empty) = match &ev {
                Event::Start(e) => (Some(e.clone()), false),
                Event::Empty(e) => (Some(e.clone()), true),
                Event::End(_) => {
                    depth = depth.saturating_sub(1);
                    if depth == 2 {
                        if let Some(v) = in_variable.take() {
                            md.variables.push(v);
                        }
                    }
                    (None, false)
                }
                Event::Eof => break,
                _ => (None, false),
            };
            let Some(e) = e else { continue };
            let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
            let a = attrs(&e, text, pos, path)?;
            if depth == 1 {
                section = name.clone();
            }
            let v3 = md.fmi_version.starts_with("3.");
            let bad = |m: String| FmuError::InvalidModelDescription { path: path.to_path_buf(), line: Some(line_of(text, pos)), message: m };
            match (depth, name.as_str()) {
                (0, "fmiModelDescription") => {
                    root_seen = true;
                    md.fmi_version = get(&a, "fmiVersion").unwrap_or_default().to_string();
                    md.model_name = get(&a, "modelName").unwrap_or_default().to_string();
                    md.guid = get(&a, "guid").or_else(|| get(&a, "instantiationToken")).unwrap_or_default().to_string();
                    md.generation_tool = get(&a, "generationTool").unwrap_or_default().to_string();
                }
                (0, other) => {
                    return Err(FmuError::InvalidModelDescription {
                        path: path.to_path_buf(),
                        line: Some(line_of(text, pos)),
                        message: format!("the root element is <{other}>, not <fmiModelDescription>"),
                    })
                }
                (1, "CoSimulation") => {
                    md.co_simulation = get(&a, "modelIdentifier").map(str::to_string);
                    md.can_get_and_set_state = flag(&a, "canGetAndSetFMUstate") || flag(&a, "canGetAndSetFMUState");
                    md.can_serialize_state = flag(&a, "canSerializeFMUstate") || flag(&a, "canSerializeFMUState");
                    md.can_interpolate_inputs = flag(&a, "canInterpolateInputs");
                    md.can_handle_variable_step = flag(&a, "canHandleVariableCommunicationStepSize");
                }
                (1, "ModelExchange") => md.model_exchange = true,
                (2, t) if v3 && section == "ModelVariables" => {
                    let vname = get(&a, "name").ok_or_else(|| bad(format!("a <{t}> variable has no name")))?.to_string();
                    let vr = get(&a, "valueReference")
                        .and_then(|v| v.trim().parse::<u32>().ok())
                        .ok_or_else(|| bad(format!("variable `{vname}` has no valid valueReference")))?;
                    let var_type = match t {
                        "Float64" => VarType::Real,
                        "Int32" => VarType::Integer,
                        "Int64" => VarType::Int64,
                        "Enumeration" => VarType::Enumeration,
                        "Boolean" => VarType::Boolean,
                        "String" => VarType::String,
                        _ => VarType::Unsupported,
                    };
                    let v = ScalarVariable {
                        name: vname,
                        value_ref: vr,
                        causality: get(&a, "causality").unwrap_or("local").to_string(),
                        variability: get(&a, "variability").unwrap_or(if var_type == VarType::Real { "continuous" } else { "discrete" }).to_string(),
                        var_type,
                        type_name: t.to_string(),
                        unit: get(&a, "unit").unwrap_or_default().to_string(),
                        start: get(&a, "start").map(str::to_string),
                        description: get(&a, "description").unwrap_or_default().to_string(),
                    };
                    if empty {
                        md.variables.push(v);
                    } else {
                        in_variable = Some(v);
                    }
                }
                (3, "Start") if v3 => {
                    if let (Some(v), Some(value)) = (in_variable.as_mut(), get(&a, "value")) {
                        v.start = Some(value.to_string());
                    }
                }
                (2, "ScalarVariable") => {
                    let vname = get(&a, "name").ok_or_else(|| bad("a ScalarVariable has no name".into()))?.to_string();
                    let vr = get(&a, "valueReference")
                        .and_then(|v| v.trim().parse::<u32>().ok())
                        .ok_or_else(|| bad(format!("variable `{vname}` has no valid valueReference")))?;
                    in_variable = Some(ScalarVariable {
                        name: vname,
                        value_ref: vr,
                        causality: get(&a, "causality").unwrap_or("local").to_string(),
                        variability: get(&a, "variability").unwrap_or("continuous").to_string(),
                        var_type: VarType::Real,
                        type_name: String::new(),
                        unit: String::new(),
                        start: None,
                        description: get(&a, "description").unwrap_or_default().to_string(),
                    });
                    if empty {
                        return Err(bad("a ScalarVariable has no type element".into()));
                    }
                }
                (3, t) if !v3 => {
                    if let Some(v) = in_variable.as_mut() {
                        v.var_type = match t {
                            "Real" => VarType::Real,
                            "Integer" => VarType::Integer,
                            "Enumeration" => VarType::Enumeration,
                            "Boolean" => VarType::Boolean,
                            "String" => VarType::String,
                            _ => v.var_type,
                        };
                        v.type_name = t.to_string();
                        v.unit = get(&a, "unit").unwrap_or_default().to_string();
                        v.start = get(&a, "start").map(str::to_string);
                    }
                }
                _ => {}
            }
            if !empty {
                depth += 1;
            }
        }
        if !root_seen {
            return Err(FmuError::InvalidModelDescription {
                path: path.to_path_buf(),
                line: None,
                message: "no <fmiModelDescription> element".into(),
            });
        }
        if depth != 0 {
            return Err(FmuError::InvalidModelDescription { path: path.to_path_buf(), line: None, message: "the document ends inside an element".into() });
        }
        Ok(md)
    }

    /// The variable of a given name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> Result<ModelDescription, FmuError> {
        ModelDescription::parse(t, Path::new("t.fmu"))
    }

    #[test]
    fn reads_a_minimal_description() {
        let md = parse(
            r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{1}" generationTool="PythonFMU 0.7">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="3" causality="output"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed"><Integer start="2"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#,
        )
        .unwrap();
        assert_eq!(md.co_simulation.as_deref(), Some("m"));
        assert!(md.can_get_and_set_state && !md.can_serialize_state);
        assert_eq!(md.variables.len(), 2);
        assert_eq!((md.variables[0].value_ref, md.variables[0].unit.as_str()), (3, "m"));
        assert_eq!((md.variables[1].var_type, md.variables[1].start.as_deref()), (VarType::Integer, Some("2")));
    }

    #[test]
    fn reads_an_fmi3_description() {
        let md = parse(
            r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{tok}">
  <CoSimulation modelIdentifier="m3" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <UnitDefinitions><Unit name="m"/></UnitDefinitions>
  <TypeDefinitions><EnumerationType name="E"><Item name="a" value="1"/></EnumerationType></TypeDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <Float64 name="x" valueReference="3" causality="output" unit="m"/>
    <Enumeration name="law" valueReference="9" causality="parameter" variability="fixed" declaredType="E" start="1"/>
    <String name="file" valueReference="10" causality="parameter" variability="fixed"><Start value="a.csv"/></String>
    <UInt8 name="b" valueReference="11" causality="local"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="3"/></ModelStructure>
</fmiModelDescription>"#,
        )
        .unwrap();
        assert_eq!((md.fmi_version.as_str(), md.guid.as_str(), md.co_simulation.as_deref()), ("3.0", "{tok}", Some("m3")));
        assert!(md.can_get_and_set_state && md.can_serialize_state && !md.can_interpolate_inputs);
        let names: Vec<_> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["time", "x", "law", "file", "b"], "units, types and the model structure are not variables");
        let x = md.variable("x").unwrap();
        assert_eq!((x.value_ref, x.var_type, x.unit.as_str(), x.causality.as_str()), (3, VarType::Real, "m", "output"));
        let law = md.variable("law").unwrap();
        assert_eq!((law.var_type, law.start.as_deref(), law.variability.as_str()), (VarType::Enumeration, Some("1"), "fixed"));
        assert_eq!(md.variable("file").unwrap().start.as_deref(), Some("a.csv"));
        assert_eq!(md.variable("b").unwrap().var_type, VarType::Unsupported);
        let e = parse(r#"<fmiModelDescription fmiVersion="3.0"><ModelVariables><Float64 name="y"/></ModelVariables></fmiModelDescription>"#).unwrap_err();
        assert!(e.to_string().contains("`y` has no valid valueReference"), "{e}");
    }

    #[test]
    fn broken_documents_name_the_line() {
        let e = parse("<fmiModelDescription fmiVersion=\"2.0\">\n<CoSimulation>\n</fmiModelDescription>").unwrap_err();
        assert!(matches!(e, FmuError::InvalidModelDescription { line: Some(3), .. }), "{e}");
        let e = parse("<other/>").unwrap_err();
        assert!(e.to_string().contains("not <fmiModelDescription>"), "{e}");
        let e = parse("<fmiModelDescription>\n<ModelVariables>\n<ScalarVariable name=\"x\"><Real/></ScalarVariable></ModelVariables></fmiModelDescription>")
            .unwrap_err();
        assert!(e.to_string().contains("valueReference") && e.to_string().contains("line 3"), "{e}");
        assert!(parse("<fmiModelDescription fmiVersion=\"2.0\">").is_err());
    }
}
