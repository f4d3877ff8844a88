//! The `modelDescription.xml` (FMI 2.0 and 3.0) and the `.fmu` archive of an FMU whose
//! variables are those of a component: every variable real, inputs without direct
//! feedthrough to the outputs, the state saved, restored and serialised. The liquid
//! FMUs of `slosh fmu export --slot fluid` are written with it.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

use crate::error::FmuError;
use crate::export::FmiVersion;
use crate::fmi2::LOG_CATEGORIES;

/// One real variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct RealVariable {
    /// Name.
    pub name: String,
    /// Value reference (the component's).
    pub value_ref: u32,
    /// `parameter`, `input`, `output` or `local`.
    pub causality: &'static str,
    /// Unit (FMI notation, `"N.m"`); empty for none.
    pub unit: String,
    /// Start value (inputs and parameters).
    pub start: Option<f64>,
    /// A sentence.
    pub description: String,
}

/// What goes into the `modelDescription.xml` of a component's FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// The model identifier (the library's name under `binaries/`).
    pub model_identifier: String,
    /// The model name.
    pub model_name: String,
    /// The GUID (FMI 2.0) and instantiation token (FMI 3.0).
    pub guid: String,
    /// A sentence on the model.
    pub description: String,
    /// The variables, in order.
    pub variables: Vec<RealVariable>,
    /// Whether the inputs may vary linearly over a step (FMI 2.0 input derivatives).
    pub can_interpolate_inputs: bool,
    /// The default experiment's start time, stop time and step \[s\] (for a liquid FMU
    /// exported from a case: the case's `start_time`, `end_time` and `coupling.dt`).
    pub default_experiment: (f64, f64, f64),
}

/// The FMI 3.0 value reference of `time` in the FMUs written here.
pub const VR3_TIME: u32 = 1_000_000;

/// `(name, [kg, m, s, rad])` of the units a component variable may use.
const UNITS: [(&str, [i32; 4]); 13] = [
    ("N.m", [1, 2, -2, 0]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("m", [0, 1, 0, 0]),
    ("m/s", [0, 1, -1, 0]),
    ("m/s2", [0, 1, -2, 0]),
    ("J", [1, 2, -2, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("kg.m2/s", [1, 2, -1, 0]),
    ("kg", [1, 0, 0, 0]),
    ("kg.m", [1, 1, 0, 0]),
    ("s", [0, 0, 1, 0]),
];

/// `s` escaped for an XML attribute or text (`&`, `<`, `>`, `'`, `"`).
pub fn escape(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

fn esc(s: &str) -> String {
    escape(s)
}

/// Whether `unit` is declared in the FMU's `UnitDefinitions` (other units are left out
/// of the variables, which then have none).
pub fn known_unit(unit: &str) -> bool {
    UNITS.iter().any(|(n, _)| *n == unit)
}

fn write_units(x: &mut String, vars: &[RealVariable]) {
    let used: Vec<&(&str, [i32; 4])> = UNITS.iter().filter(|(n, _)| vars.iter().any(|v| v.unit == *n)).collect();
    if used.is_empty() {
        return;
    }
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, dims) in used {
        let mut base = String::new();
        for (k, v) in ["kg", "m", "s", "rad"].iter().zip(dims) {
            if *v != 0 {
                let _ = write!(base, r#" {k}="{v}""#);
            }
        }
        let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#, esc(name));
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
}

fn unit_attr(v: &RealVariable) -> String {
    if known_unit(&v.unit) {
        format!(r#" unit="{}""#, esc(&v.unit))
    } else {
        String::new()
    }
}

fn variability_initial(v: &RealVariable) -> (&'static str, &'static str) {
    match v.causality {
        "parameter" => ("fixed", r#" initial="exact""#),
        "input" => ("continuous", ""),
        _ => ("continuous", r#" initial="calculated""#),
    }
}

/// `modelDescription.xml` for FMI 2.0 (co-simulation).
pub fn model_description_fmi2(d: &Description, version: &str) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" author="slosh" version="{}" generationTool="slosh {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        esc(&d.model_name),
        esc(&d.guid),
        esc(&d.description),
        esc(version),
        esc(version)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="{}" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">"#,
        esc(&d.model_identifier),
        d.can_interpolate_inputs
    );
    let _ = writeln!(x, "  </CoSimulation>");
    write_units(&mut x, &d.variables);
    let _ = writeln!(x, "  <LogCategories>");
    for (n, desc) in LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{n}" description="{}"/>"#, esc(desc));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let (start, stop, step) = d.default_experiment;
    let _ = writeln!(x, r#"  <DefaultExperiment startTime="{start:?}" stopTime="{stop:?}" stepSize="{step:?}"/>"#);
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in d.variables.iter().enumerate() {
        let (variability, initial) = variability_initial(v);
        let _ = writeln!(x, "    <!-- index {} -->", i + 1);
        let start = v.start.filter(|_| v.causality == "parameter" || v.causality == "input").map(|s| format!(r#" start="{s:?}""#)).unwrap_or_default();
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{variability}"{initial}><Real{}{start}/></ScalarVariable>"#,
            esc(&v.name),
            v.value_ref,
            esc(&v.description),
            v.causality,
            unit_attr(v)
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
    // No output depends directly on an input: the moment and the liquid's variables are
    // functions of its state, which the inputs change only through a step.
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<usize> = d.variables.iter().enumerate().filter(|(_, v)| v.causality == "output").map(|(i, _)| i + 1).collect();
    if !outputs.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{i}" dependencies=""/>"#);
        }
        let _ = writeln!(x, "    </Outputs>");
        let _ = writeln!(x, "    <InitialUnknowns>");
        for i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `modelDescription.xml` for FMI 3.0 (co-simulation, no event mode, inputs held).
pub fn model_description_fmi3(d: &Description, version: &str) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" author="slosh" version="{}" generationTool="slosh {}" variableNamingConvention="flat">"#,
        esc(&d.model_name),
        esc(&d.guid),
        esc(&d.description),
        esc(version),
        esc(version)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#,
        esc(&d.model_identifier)
    );
    let mut with_time = d.variables.clone();
    with_time.push(RealVariable { name: "time".into(), value_ref: VR3_TIME, causality: "independent", unit: "s".into(), start: None, description: String::new() });
    write_units(&mut x, &with_time);
    let _ = writeln!(x, "  <LogCategories>");
    for (n, desc) in crate::fmi3::LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{n}" description="{}"/>"#, esc(desc));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let (start, stop, step) = d.default_experiment;
    let _ = writeln!(x, r#"  <DefaultExperiment startTime="{start:?}" stopTime="{stop:?}" stepSize="{step:?}"/>"#);
    let _ = writeln!(x, "  <ModelVariables>");
    let _ = writeln!(x, r#"    <Float64 name="time" valueReference="{VR3_TIME}" causality="independent" variability="continuous" unit="s" description="simulation time"/>"#);
    for v in &d.variables {
        let (variability, initial) = variability_initial(v);
        let start = v.start.filter(|_| v.causality == "parameter" || v.causality == "input").map(|s| format!(r#" start="{s:?}""#)).unwrap_or_default();
        let _ = writeln!(
            x,
            r#"    <Float64 name="{}" valueReference="{}" description="{}" causality="{}" variability="{variability}"{initial}{}{start}/>"#,
            esc(&v.name),
            v.value_ref,
            esc(&v.description),
            v.causality,
            unit_attr(v)
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    for v in d.variables.iter().filter(|v| v.causality == "output") {
        let _ = writeln!(x, r#"    <Output valueReference="{}" dependencies=""/>"#, v.value_ref);
    }
    for v in d.variables.iter().filter(|v| v.causality == "output") {
        let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}"/>"#, v.value_ref);
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// A short `documentation/index.html`: the model, its interface and its variables.
pub fn documentation_html(d: &Description, version: &str, fmi: FmiVersion, about: &str) -> String {
    let mut rows = String::new();
    for v in &d.variables {
        let start = v.start.map(|s| format!("{s}")).unwrap_or_default();
        let _ = writeln!(rows, "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>", esc(&v.name), v.causality, esc(&v.unit), esc(&start), esc(&v.description));
    }
    let (fmi_name, inputs) = match fmi {
        FmiVersion::V2 if d.can_interpolate_inputs => ("2.0", "Between communication points the inputs are held, or vary linearly when their first derivatives are set with <code>fmi2SetRealInputDerivatives</code>."),
        FmiVersion::V2 => ("2.0", "Between communication points the inputs are held."),
        FmiVersion::V3 => ("3.0", "Between communication points the inputs are held (FMI 3.0 has no input derivatives)."),
    };
    format!(
        r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{id}</title></head><body>
<h1>{id}: {name}</h1>
<p>FMI {fmi_name} co-simulation FMU exported by slosh {version}. {about}</p>
<p>{inputs} The state can be saved, restored and serialised, so an implicit master can
repeat a step.</p>
<table border="1"><tr><th>name</th><th>causality</th><th>unit</th><th>start</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        id = esc(&d.model_identifier),
        name = esc(&d.model_name),
        about = esc(about),
    )
}

/// Writes an FMU archive at `path`: `modelDescription.xml`, the library as
/// `binaries/<platform>/<modelIdentifier>.so` (`linux64` for FMI 2.0, `x86_64-linux`
/// for FMI 3.0), the files of `resources` under `resources/`, and the documentation.
pub fn write_archive(path: &Path, model_identifier: &str, fmi: FmiVersion, model_description: String, library: Vec<u8>, resources: Vec<(String, Vec<u8>)>, documentation: String) -> Result<PathBuf, FmuError> {
    let platform = match fmi {
        FmiVersion::V2 => "linux64",
        FmiVersion::V3 => "x86_64-linux",
    };
    let mut entries: Vec<(String, Vec<u8>, u32)> = vec![
        ("modelDescription.xml".into(), model_description.into_bytes(), 0o644),
        (format!("binaries/{platform}/{model_identifier}.so"), library, 0o755),
    ];
    for (name, data) in resources {
        entries.push((format!("resources/{name}"), data, 0o644));
    }
    entries.push(("documentation/index.html".into(), documentation.into_bytes(), 0o644));
    let pack = |m: String| FmuError::Package { path: path.to_path_buf(), message: m };
    let file = std::fs::File::create(path).map_err(|source| FmuError::Io { path: path.to_path_buf(), source })?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, data, mode) in entries {
        let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated).unix_permissions(mode);
        zip.start_file(name.as_str(), opts).map_err(|e| pack(format!("{name}: {e}")))?;
        zip.write_all(&data).map_err(|e| pack(format!("{name}: {e}")))?;
    }
    zip.finish().map_err(|e| pack(e.to_string()))?;
    Ok(path.to_path_buf())
}

/// A GUID made from the bytes `data` (two 64-bit FNV-1a hashes with different seeds):
/// the same settings give the same GUID, other settings another.
pub fn guid_of(data: &[u8]) -> String {
    let fnv = |seed: u64| data.iter().fold(seed, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x84222325_cbf29ce4));
    format!("{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}", a >> 32, (a >> 16) & 0xffff, a & 0xffff, b >> 48, b & 0xffff_ffff_ffff)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::ModelDescription;

    fn desc() -> Description {
        Description {
            model_identifier: "Liquid".into(),
            model_name: "a liquid".into(),
            guid: guid_of(b"x"),
            description: "d".into(),
            variables: vec![
                RealVariable { name: "phi".into(), value_ref: 0, causality: "input", unit: "rad".into(), start: Some(0.0), description: "roll".into() },
                RealVariable { name: "Q_fluid".into(), value_ref: 3, causality: "output", unit: "N.m".into(), start: None, description: "moment".into() },
                RealVariable { name: "n".into(), value_ref: 4, causality: "local", unit: String::new(), start: None, description: "count".into() },
            ],
            can_interpolate_inputs: true,
            default_experiment: (0.0, 1.0, 0.001),
        }
    }

    /// Both versions read back through the project's own parser with their flags and
    /// variables; GUIDs follow their data.
    #[test]
    fn descriptions_read_back() {
        let d = desc();
        let md = ModelDescription::parse(&model_description_fmi2(&d, "1"), Path::new("x.fmu")).unwrap();
        assert_eq!(md.fmi_version, "2.0");
        assert!(md.can_get_and_set_state && md.can_serialize_state && md.can_interpolate_inputs);
        assert_eq!(md.variables.len(), 3);
        assert_eq!(md.variable("Q_fluid").unwrap().value_ref, 3);
        let md3 = ModelDescription::parse(&model_description_fmi3(&d, "1"), Path::new("x.fmu")).unwrap();
        assert_eq!(md3.fmi_version, "3.0");
        assert_eq!(md3.guid, d.guid);
        assert_ne!(guid_of(b"x"), guid_of(b"y"));
        assert_eq!(guid_of(b"x").len(), 38);
    }
}
