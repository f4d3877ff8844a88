//! The roll FMU's interface: its variables, value references and defaults, and its
//! `modelDescription.xml` and documentation for FMI 2.0 and 3.0, shared by the
//! library's slave (`slosh_roll_fmu::slave`) and by the exporter ([`crate::export`]).
//!
//! The real variables are derived from the component the FMU runs,
//! `slosh_structure::StructureComponent<SphericRoll>` ([`component_variables`]): the
//! same names, value references (`0..=13`), causalities and units, the FMU forwards
//! them unchanged; the parameters' descriptions are those of the model's table of
//! parameters ([`RollParams::TABLE`]). The FMU adds the settings that the native case
//! file gives outside the model's parameters: the real ones are the table
//! [`REAL_SETTINGS`] (value references from [`VR_FIRST_SETTING`] on, in its order), the
//! mass-motion law ([`VR_MASS_MOTION`], an enumeration) and its file
//! ([`VR_MASS_MOTION_FILE`], a string).

use std::fmt::Write as _;
use std::sync::Arc;

use slosh_coupler::interface::{PHI, PHI_DDOT, PHI_DOT, Q_FLUID, XI, XI_DOT};
use slosh_coupler::{Causality, Component};
use slosh_fmu::describe::escape as esc;
use slosh_fmu::fmi2::LOG_CATEGORIES;
use slosh_structure::{RollParams, SphericRoll, Still, StructureComponent};

/// The model identifier: the library's name inside `binaries/linux64/`.
pub const MODEL_IDENTIFIER: &str = "RollSdof";
/// The model name.
pub const MODEL_NAME: &str = "SPHERIC Test 9 roll model";
/// The GUID written into `modelDescription.xml` (FMI 3.0: the instantiation token) and
/// checked at instantiation. Fixed: FMUs exported earlier and the tools that saved it
/// with their settings name it.
pub const GUID: &str = "{5d0c3a7e-8b41-4f1e-9a2d-6c1f0e9b7a31}";
/// The measured record shipped under `resources/` and used by the `table` law.
pub const TABLE_RESOURCE: &str = "spheric9_T1-94_A100mm.csv";

/// The value reference of the first real setting of [`REAL_SETTINGS`]; the others follow.
pub const VR_FIRST_SETTING: u32 = 100;
/// Integer (enumeration) value reference of `mass_motion`.
pub const VR_MASS_MOTION: u32 = 0;
/// String value reference of `mass_motion_file`.
pub const VR_MASS_MOTION_FILE: u32 = 0;

/// The FMU's settings: the model parameters plus the law, initial state and sub-step.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// The model parameters.
    pub params: RollParams,
    /// Largest RK4 sub-step \[s\].
    pub max_substep: f64,
    /// Initial roll angle \[rad\].
    pub phi_start: f64,
    /// Initial roll rate [rad/s].
    pub phi_dot_start: f64,
    /// Sinusoid amplitude \[m\].
    pub amplitude: f64,
    /// Sinusoid period \[s\].
    pub period: f64,
    /// Sinusoid phase \[deg\].
    pub phase_deg: f64,
    /// Sinusoid ramp \[s\].
    pub ramp: f64,
    /// Position of a still mass \[m\].
    pub xi_still: f64,
    /// The table law's mean period \[s\] (0: as tabulated).
    #[serde(default)]
    pub table_period: f64,
    /// The `mass_motion` enumeration value.
    pub law: i32,
    /// The table law's file.
    pub file: String,
}

impl Default for Settings {
    /// The start values of `modelDescription.xml`: the model's default parameters (the
    /// component's start values) and those of [`REAL_SETTINGS`].
    fn default() -> Self {
        let mut s = Settings {
            params: RollParams::default(),
            max_substep: 0.0,
            phi_start: 0.0,
            phi_dot_start: 0.0,
            amplitude: 0.0,
            period: 0.0,
            phase_deg: 0.0,
            ramp: 0.0,
            xi_still: 0.0,
            table_period: 0.0,
            law: Law::Table as i32,
            file: TABLE_RESOURCE.to_string(),
        };
        for r in &REAL_SETTINGS {
            *(r.field)(&mut s) = r.start;
        }
        s
    }
}

/// One real setting of the FMU beside the component's parameters.
#[derive(Clone, Copy, Debug)]
pub struct RealSetting {
    /// Its name in `modelDescription.xml`.
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Its start value.
    pub start: f64,
    /// A sentence.
    pub description: &'static str,
    /// Its field in the FMU's settings.
    pub field: fn(&mut Settings) -> &mut f64,
}

/// The FMU's real settings, in value-reference order from [`VR_FIRST_SETTING`]
/// (`max_substep` is 100, `table_period` 108): new ones go at the end, so that the
/// value references of FMUs already exported never change.
pub const REAL_SETTINGS: [RealSetting; 9] = [
    RealSetting { name: "max_substep", unit: "s", start: 5e-4, description: "largest RK4 sub-step inside a communication step", field: |s| &mut s.max_substep },
    RealSetting { name: "phi_start", unit: "rad", start: 0.0, description: "initial roll angle", field: |s| &mut s.phi_start },
    RealSetting { name: "phi_dot_start", unit: "rad/s", start: 0.0, description: "initial roll rate", field: |s| &mut s.phi_dot_start },
    RealSetting { name: "amplitude", unit: "m", start: -0.1, description: "sinusoid law: amplitude (negative starts towards -x)", field: |s| &mut s.amplitude },
    RealSetting { name: "period", unit: "s", start: 1.957, description: "sinusoid law: period", field: |s| &mut s.period },
    RealSetting { name: "phase_deg", unit: "deg", start: 0.0, description: "sinusoid law: phase", field: |s| &mut s.phase_deg },
    RealSetting { name: "ramp", unit: "s", start: 0.0, description: "sinusoid law: ramp time (0: none)", field: |s| &mut s.ramp },
    RealSetting { name: "xi_still", unit: "m", start: 0.0, description: "still law: position of the mass", field: |s| &mut s.xi_still },
    RealSetting {
        name: "table_period",
        unit: "s",
        start: 0.0,
        description: "table law: the mean period to play the table at, its shape kept (0: as tabulated; the case file's structure.mass_motion.period)",
        field: |s| &mut s.table_period,
    },
];

/// The real setting with value reference `vr`, if it is one.
pub fn real_setting(vr: u32) -> Option<&'static RealSetting> {
    vr.checked_sub(VR_FIRST_SETTING).and_then(|k| REAL_SETTINGS.get(k as usize))
}

/// The component the FMU runs, built with the default parameters and a still mass: the
/// source of the FMU's real variables (its interface does not depend on the law).
pub fn reference_component() -> StructureComponent<SphericRoll> {
    let model = SphericRoll::new(RollParams::default(), Arc::new(Still { xi: 0.0 }), 0.0, 0.0, 0.0, 5e-4).expect("the default roll parameters are valid");
    StructureComponent::new("roll", model)
}

/// The component's variables as the FMU's: `(name, value reference, causality, unit,
/// start, description)`, the start values those of the component's inputs (0) and
/// parameters (their defaults), a parameter's description that of the model's table.
pub fn component_variables() -> Vec<(String, u32, Causality, String, Option<f64>, String)> {
    let mut c = reference_component();
    c.variables()
        .to_vec()
        .into_iter()
        .map(|v| {
            let start = match v.causality {
                Causality::Input => Some(0.0),
                Causality::Parameter => c.get_real(v.value_ref).ok(),
                _ => None,
            };
            let description = match (v.causality, RollParams::parameter(&v.name)) {
                (Causality::Parameter, Some(d)) => d.description.to_string(),
                _ => v.description.clone(),
            };
            (v.name, v.value_ref, v.causality, v.unit, start, description)
        })
        .collect()
}

/// The value reference of the real variable `name` (the component's or a setting).
pub fn real_vr(name: &str) -> Option<u32> {
    variables().into_iter().find(|v| v.name == name && matches!(v.kind, Kind::Real { .. })).map(|v| v.value_ref)
}

/// The mass-motion laws selectable through the `mass_motion` enumeration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// The table `mass_motion_file` (the measured record by default), interpolated.
    Table = 1,
    /// `xi = A sin(2 pi t / T + phase)` with an optional ramp.
    Sinusoid = 2,
    /// The mass held at `xi_still`.
    Still = 3,
}

impl Law {
    /// The law from its enumeration value.
    pub fn from_value(v: i32) -> Option<Self> {
        match v {
            1 => Some(Law::Table),
            2 => Some(Law::Sinusoid),
            3 => Some(Law::Still),
            _ => None,
        }
    }
}

/// Type of a variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A real with its unit and, for parameters and inputs, its start value.
    Real {
        /// Unit name (declared in `UnitDefinitions`).
        unit: String,
        /// Start value.
        start: Option<f64>,
    },
    /// The `MassMotionLaw` enumeration.
    Law {
        /// Start value.
        start: i32,
    },
    /// A string.
    Text {
        /// Start value.
        start: &'static str,
    },
}

/// One scalar variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuVariable {
    /// Name.
    pub name: String,
    /// Value reference (per type).
    pub value_ref: u32,
    /// `parameter`, `input`, `output` or `local`.
    pub causality: &'static str,
    /// Type, unit and start.
    pub kind: Kind,
    /// A sentence.
    pub description: String,
}

/// The roll FMU's dependencies by variable name, for both versions' `ModelStructure`:
/// each output's direct dependencies while stepping (only `phi_ddot` depends on the
/// input; the others on the state alone), and each initial unknown's at
/// initialisation (`phi` and `phi_dot` the start values, `xi` and `xi_dot` the
/// mass-motion law, `phi_ddot` every parameter and input, in `vars` order: the
/// equation of motion).
type Dependencies<'a> = [(&'a str, Vec<&'a str>); 5];

fn model_structure(vars: &[FmuVariable]) -> (Dependencies<'_>, Dependencies<'_>) {
    let outputs = [(PHI.name, vec![]), (PHI_DOT.name, vec![]), (PHI_DDOT.name, vec![Q_FLUID.name]), (XI.name, vec![]), (XI_DOT.name, vec![])];
    let law = ["mass_motion", "mass_motion_file", "amplitude", "period", "phase_deg", "ramp", "xi_still"];
    let all: Vec<&str> = vars.iter().filter(|v| v.causality == "parameter" || v.causality == "input").map(|v| v.name.as_str()).collect();
    let initial = [
        (PHI.name, vec!["phi_start"]),
        (PHI_DOT.name, vec!["phi_dot_start"]),
        (PHI_DDOT.name, all),
        (XI.name, law.to_vec()),
        (XI_DOT.name, law.to_vec()),
    ];
    (outputs, initial)
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

/// Every variable of the roll FMU, in `ModelVariables` order: the component's
/// ([`component_variables`]), then the real settings ([`REAL_SETTINGS`]), the law and
/// its file.
pub fn variables() -> Vec<FmuVariable> {
    let mut v: Vec<FmuVariable> = component_variables()
        .into_iter()
        .map(|(name, value_ref, c, unit, start, description)| FmuVariable { name, value_ref, causality: causality_name(c), kind: Kind::Real { unit, start }, description })
        .collect();
    v.extend(REAL_SETTINGS.iter().zip(VR_FIRST_SETTING..).map(|(s, value_ref)| FmuVariable {
        name: s.name.into(),
        value_ref,
        causality: "parameter",
        kind: Kind::Real { unit: s.unit.into(), start: Some(s.start) },
        description: s.description.into(),
    }));
    v.extend([
        FmuVariable {
            name: "mass_motion".into(),
            value_ref: VR_MASS_MOTION,
            causality: "parameter",
            kind: Kind::Law { start: Law::Table as i32 },
            description: "mass-motion law: 1 table (from resources), 2 sinusoid, 3 still".into(),
        },
        FmuVariable {
            name: "mass_motion_file".into(),
            value_ref: VR_MASS_MOTION_FILE,
            causality: "parameter",
            kind: Kind::Text { start: TABLE_RESOURCE },
            description: "table law: CSV file (t_s, xi_m, dxi_dt_m_s, d2xi_dt2_m_s2), relative to the FMU's resources or absolute".into(),
        },
    ]);
    v
}

/// `(name, [kg, m, s, rad], factor)` of every unit the variables use.
const UNITS: [(&str, [i32; 4], f64); 14] = [
    ("N.m", [1, 2, -2, 0], 1.0),
    ("rad", [0, 0, 0, 1], 1.0),
    ("rad/s", [0, 0, -1, 1], 1.0),
    ("rad/s2", [0, 0, -2, 1], 1.0),
    ("m", [0, 1, 0, 0], 1.0),
    ("m/s", [0, 1, -1, 0], 1.0),
    ("m/s2", [0, 1, -2, 0], 1.0),
    ("J", [1, 2, -2, 0], 1.0),
    ("kg.m2", [1, 2, 0, 0], 1.0),
    ("kg", [1, 0, 0, 0], 1.0),
    ("kg.m", [1, 1, 0, 0], 1.0),
    ("N.m.s/rad", [1, 2, -1, -1], 1.0),
    ("s", [0, 0, 1, 0], 1.0),
    ("deg", [0, 0, 0, 1], std::f64::consts::PI / 180.0),
];

/// Writes `modelDescription.xml` of the roll FMU (FMI 2.0, co-simulation).
pub fn model_description(version: &str) -> String {
    let vars = variables();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{GUID}" description="{}" author="slosh" version="{}" generationTool="slosh {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        esc(MODEL_NAME),
        esc("One-degree-of-freedom roll of the SPHERIC Test 9 tank with the moving mass, linear damping and Coulomb dry friction (stick/slip); input: the liquid's moment Q_fluid"),
        esc(version),
        esc(version)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">"#
    );
    let _ = writeln!(x, "  </CoSimulation>");
    write_units(&mut x);
    let _ = writeln!(x, "  <TypeDefinitions>");
    let _ = writeln!(x, r#"    <SimpleType name="MassMotionLaw">"#);
    let _ = writeln!(x, r#"      <Enumeration>"#);
    for (n, v, d) in [("table", 1, "tabulated from mass_motion_file"), ("sinusoid", 2, "sinusoid"), ("still", 3, "held still")] {
        let _ = writeln!(x, r#"        <Item name="{n}" value="{v}" description="{d}"/>"#);
    }
    let _ = writeln!(x, r#"      </Enumeration>"#);
    let _ = writeln!(x, r#"    </SimpleType>"#);
    let _ = writeln!(x, "  </TypeDefinitions>");
    let _ = writeln!(x, "  <LogCategories>");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{n}" description="{}"/>"#, esc(d));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(x, r#"  <DefaultExperiment startTime="0" stopTime="31.5" stepSize="0.001"/>"#);
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in vars.iter().enumerate() {
        let (variability, initial) = match v.causality {
            "parameter" => ("fixed", r#" initial="exact""#),
            "input" => ("continuous", ""),
            _ => ("continuous", r#" initial="calculated""#),
        };
        let _ = writeln!(x, "    <!-- index {} -->", i + 1);
        let _ = write!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{variability}"{initial}>"#,
            esc(&v.name),
            v.value_ref,
            esc(&v.description),
            v.causality
        );
        match &v.kind {
            Kind::Real { unit, start } => {
                let start = start.map(|s| format!(r#" start="{s:?}""#)).unwrap_or_default();
                let _ = write!(x, r#"<Real unit="{}"{start}/>"#, esc(unit));
            }
            Kind::Law { start } => {
                let _ = write!(x, r#"<Enumeration declaredType="MassMotionLaw" start="{start}"/>"#);
            }
            Kind::Text { start } => {
                let _ = write!(x, r#"<String start="{}"/>"#, esc(start));
            }
        }
        let _ = writeln!(x, "</ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let index = |name: &str| vars.iter().position(|v| v.name == name).map(|i| i + 1).unwrap_or(0);
    let list = |names: &[&str]| {
        let mut ix: Vec<usize> = names.iter().map(|n| index(n)).collect();
        ix.sort_unstable();
        ix.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
    };
    let (outputs, initial) = model_structure(&vars);
    let _ = writeln!(x, "  <ModelStructure>");
    let _ = writeln!(x, "    <Outputs>");
    for (n, deps) in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{}" dependencies="{}"/>"#, index(n), list(deps));
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for (n, deps) in &initial {
        let _ = writeln!(x, r#"      <Unknown index="{}" dependencies="{}"/>"#, index(n), list(deps));
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// FMI 3.0 value reference of the independent variable `time`.
pub const VR3_TIME: u32 = 1000;
/// FMI 3.0 value reference of `mass_motion` (value references are unique across types).
pub const VR3_MASS_MOTION: u32 = 200;
/// FMI 3.0 value reference of `mass_motion_file`.
pub const VR3_MASS_MOTION_FILE: u32 = 201;

/// The FMI 3.0 value reference of a variable.
pub fn value_ref_fmi3(v: &FmuVariable) -> u32 {
    match v.kind {
        Kind::Real { .. } => v.value_ref,
        Kind::Law { .. } => VR3_MASS_MOTION,
        Kind::Text { .. } => VR3_MASS_MOTION_FILE,
    }
}

/// Writes `modelDescription.xml` of the roll FMU for FMI 3.0 (co-simulation, no event
/// mode, inputs held over a step).
pub fn model_description_fmi3(version: &str) -> String {
    let vars = variables();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{GUID}" description="{}" author="slosh" version="{}" generationTool="slosh {}" variableNamingConvention="flat">"#,
        esc(MODEL_NAME),
        esc("One-degree-of-freedom roll of the SPHERIC Test 9 tank with the moving mass, linear damping and Coulomb dry friction (stick/slip); input: the liquid's moment Q_fluid"),
        esc(version),
        esc(version)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#
    );
    write_units(&mut x);
    let _ = writeln!(x, "  <TypeDefinitions>");
    let _ = writeln!(x, r#"    <EnumerationType name="MassMotionLaw">"#);
    for (n, v, d) in [("table", 1, "tabulated from mass_motion_file"), ("sinusoid", 2, "sinusoid"), ("still", 3, "held still")] {
        let _ = writeln!(x, r#"      <Item name="{n}" value="{v}" description="{d}"/>"#);
    }
    let _ = writeln!(x, r#"    </EnumerationType>"#);
    let _ = writeln!(x, "  </TypeDefinitions>");
    let _ = writeln!(x, "  <LogCategories>");
    for (n, d) in slosh_fmu::fmi3::LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{n}" description="{}"/>"#, esc(d));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(x, r#"  <DefaultExperiment startTime="0" stopTime="31.5" stepSize="0.001"/>"#);
    let _ = writeln!(x, "  <ModelVariables>");
    let _ = writeln!(x, r#"    <Float64 name="time" valueReference="{VR3_TIME}" causality="independent" variability="continuous" unit="s" description="simulation time"/>"#);
    for v in &vars {
        let (variability, initial) = match v.causality {
            "parameter" => ("fixed", r#" initial="exact""#),
            "input" => ("continuous", ""),
            _ => ("continuous", r#" initial="calculated""#),
        };
        let head = format!(
            r#"name="{}" valueReference="{}" description="{}" causality="{}" variability="{variability}"{initial}"#,
            esc(&v.name),
            value_ref_fmi3(v),
            esc(&v.description),
            v.causality
        );
        match &v.kind {
            Kind::Real { unit, start } => {
                let start = start.map(|s| format!(r#" start="{s:?}""#)).unwrap_or_default();
                let _ = writeln!(x, r#"    <Float64 {head} unit="{}"{start}/>"#, esc(unit));
            }
            Kind::Law { start } => {
                let _ = writeln!(x, r#"    <Enumeration {head} declaredType="MassMotionLaw" start="{start}"/>"#);
            }
            Kind::Text { start } => {
                let _ = writeln!(x, r#"    <String {head}><Start value="{}"/></String>"#, esc(start));
            }
        }
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let vr = |name: &str| vars.iter().find(|v| v.name == name).map(value_ref_fmi3).unwrap_or(u32::MAX);
    let list = |names: &[&str]| names.iter().map(|n| vr(n).to_string()).collect::<Vec<_>>().join(" ");
    let _ = writeln!(x, "  <ModelStructure>");
    let (outputs, initial) = model_structure(&vars);
    for (n, deps) in outputs {
        let _ = writeln!(x, r#"    <Output valueReference="{}" dependencies="{}"/>"#, vr(n), list(&deps));
    }
    for (n, deps) in initial {
        let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}" dependencies="{}"/>"#, vr(n), list(&deps));
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// The short documentation written to `documentation/index.html` of the FMI 2.0 FMU.
pub fn documentation_html(version: &str) -> String {
    documentation_html_for(version, false)
}

/// The documentation of the FMI 2.0 (`fmi3` false) or the FMI 3.0 FMU.
pub fn documentation_html_for(version: &str, fmi3: bool) -> String {
    let mut rows = String::new();
    for v in variables() {
        let (unit, start) = match &v.kind {
            Kind::Real { unit, start } => (unit.to_string(), start.map(|s| format!("{s}")).unwrap_or_default()),
            Kind::Law { start } => (String::new(), start.to_string()),
            Kind::Text { start } => (String::new(), start.to_string()),
        };
        let _ = writeln!(
            rows,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&v.name),
            v.causality,
            esc(&unit),
            esc(&start),
            esc(&v.description)
        );
    }
    format!(
        r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{MODEL_IDENTIFIER}</title></head><body>
<h1>{MODEL_IDENTIFIER}: {name}</h1>
<p>FMI {fmi} co-simulation FMU exported by slosh {version}. It runs the same roll model as
<code>slosh run</code> with a <code>spheric_roll</code> structure:</p>
<pre>[I0 + m xi^2] phi'' + 2 m xi xi' phi' - g S_G sin(phi) + m g xi cos(phi) = -K_df sign(phi') - B_phi phi' + Q_fluid</pre>
<p>The dry friction is modelled with true stick and slip. The moving mass follows the
measured SPHERIC record shipped in <code>resources/{TABLE_RESOURCE}</code> by default
(<code>mass_motion</code> = 1), a sinusoid (2) or stays still (3). {inputs} The state can
be saved, restored and serialised.</p>
<table border="1"><tr><th>name</th><th>causality</th><th>unit</th><th>start</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        name = esc(MODEL_NAME),
        fmi = if fmi3 { "3.0" } else { "2.0" },
        inputs = if fmi3 {
            "Between communication points the input is held (FMI 3.0 has no input derivatives)."
        } else {
            "Between communication points the input is held, or varies linearly when its first derivative is set with <code>fmi2SetRealInputDerivatives</code>."
        }
    )
}

/// The `UnitDefinitions` element, the same in FMI 2.0 and 3.0.
fn write_units(x: &mut String) {
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, [kg, m, s, rad], factor) in UNITS {
        let mut base = String::new();
        for (k, v) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
            if v != 0 {
                let _ = write!(base, r#" {k}="{v}""#);
            }
        }
        if factor != 1.0 {
            let _ = write!(base, r#" factor="{factor:?}""#);
        }
        let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#, esc(name));
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
}

#[cfg(test)]
mod tests {
    use super::*;
    use slosh_fmu::{ModelDescription, VarType};

    /// The value references and names of every variable, as FMUs exported earlier,
    /// their `modelDescription.xml`, the tests and the docs know them: deriving them
    /// from the component must not move one.
    #[test]
    fn value_references_are_those_of_earlier_exports() {
        let reals = [
            "Q_fluid", "phi", "phi_dot", "phi_ddot", "xi", "xi_dot", "work_fluid", "inertia", "I0", "m", "S_G", "K_df", "B_phi", "g",
        ];
        let settings = ["max_substep", "phi_start", "phi_dot_start", "amplitude", "period", "phase_deg", "ramp", "xi_still", "table_period"];
        let expected: Vec<(String, u32)> =
            reals.iter().zip(0..).chain(settings.iter().zip(100..)).map(|(n, vr)| (n.to_string(), vr)).chain([("mass_motion".into(), 0), ("mass_motion_file".into(), 0)]).collect();
        let got: Vec<(String, u32)> = variables().into_iter().map(|v| (v.name, v.value_ref)).collect();
        assert_eq!(got, expected);
        assert_eq!(real_vr("table_period"), Some(108));
        let fmi3: Vec<u32> = variables().iter().map(value_ref_fmi3).collect();
        assert_eq!(&fmi3[23..], &[VR3_MASS_MOTION, VR3_MASS_MOTION_FILE]);
        // Every unit is declared.
        for v in variables() {
            if let Kind::Real { unit, .. } = &v.kind {
                assert!(UNITS.iter().any(|(n, _, _)| n == unit), "{}: unit {unit} is not declared", v.name);
            }
        }
    }

    #[test]
    fn model_description_reads_back() {
        let text = model_description("9.9");
        let md = ModelDescription::parse(&text, std::path::Path::new("x.fmu")).unwrap();
        assert_eq!(md.fmi_version, "2.0");
        assert_eq!(md.co_simulation.as_deref(), Some(MODEL_IDENTIFIER));
        assert!(md.can_get_and_set_state && md.can_serialize_state && md.can_interpolate_inputs && md.can_handle_variable_step);
        assert_eq!(md.guid, GUID);
        assert_eq!(md.variables.len(), variables().len());
        let law = md.variable("mass_motion").unwrap();
        assert_eq!((law.var_type, law.start.as_deref()), (VarType::Enumeration, Some("1")));
        let kdf = md.variable("K_df").unwrap();
        assert_eq!((kdf.value_ref, kdf.unit.as_str(), kdf.start.as_deref()), (11, "N.m", Some("0.54")));
        // Every index in ModelStructure points at an output, and phi_ddot alone depends
        // on Q_fluid during stepping.
        let outputs = text.split("<Outputs>").nth(1).unwrap().split("</Outputs>").next().unwrap();
        let q_index = md.variables.iter().position(|v| v.name == "Q_fluid").unwrap() + 1;
        for line in outputs.lines().filter(|l| l.contains("<Unknown")) {
            let idx: usize = line.split("index=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap();
            let v = &md.variables[idx - 1];
            assert_eq!(v.causality, "output");
            let deps = line.split("dependencies=\"").nth(1).unwrap().split('"').next().unwrap();
            assert_eq!(deps == q_index.to_string(), v.name == "phi_ddot", "{line}");
        }
    }
}

