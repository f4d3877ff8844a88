//! A Python object as a co-simulation component: the protocol of docs/python.md
//! ("Components written in Python") behind [`slosh_coupler::Component`], so that the
//! coupler steps it as it steps the built-in ones.
//!
//! The object declares `variables` (name, causality, unit, description, start value)
//! and steps in `do_step(t, dt, inputs, derivatives)`, which returns its outputs at
//! `t + dt`; `enter_initialization(t0)` and `initialize(t0, inputs)` (optional) return
//! the outputs at the start; `save()` / `restore(state)` (optional, both) let an
//! implicit scheme repeat a step. The adapter keeps every variable's current value, so
//! the coupler reads outputs without calling Python; the outputs are those the last call
//! returned (no direct feedthrough from the inputs set since).

use std::sync::{Arc, Mutex};

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use slosh_coupler::{Causality, Component, ComponentError, SavedState, ValueRef, Variable};

/// The first exception a Python component raised in a run, kept so that the Python
/// side can raise it (with its traceback) as the cause of the run's failure.
pub type PythonErrors = Arc<Mutex<Option<PyErr>>>;

/// A Python object in a slot.
pub struct PyComponent {
    slot: String,
    /// `Python component `ClassName``, for messages.
    label: String,
    obj: Py<PyAny>,
    variables: Vec<Variable>,
    values: Vec<f64>,
    slopes: Vec<f64>,
    derivatives: bool,
    saves: bool,
    initialized: bool,
    errors: PythonErrors,
}

/// What `save_state` keeps: the object's own state (what its `save` returned) and the
/// adapter's values.
struct Saved {
    state: Py<PyAny>,
    values: Vec<f64>,
    slopes: Vec<f64>,
}

fn causality(s: &str) -> Option<Causality> {
    Some(match s {
        "parameter" => Causality::Parameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        _ => return None,
    })
}

impl PyComponent {
    /// Reads the object's `variables` and optional capabilities; a protocol error is a
    /// TypeError naming the slot and the object's class.
    pub fn new(py: Python<'_>, slot: &str, obj: Py<PyAny>, errors: PythonErrors) -> PyResult<Self> {
        let b = obj.bind(py);
        let class = b.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        let label = format!("Python component `{class}`");
        let bad = |m: String| PyTypeError::new_err(format!("the {slot} slot's {label}: {m}"));
        if !b.hasattr("variables")? {
            return Err(bad("it has no `variables` (a list of (name, causality, unit, description, start))".into()));
        }
        let mut vars = b.getattr("variables")?;
        if vars.is_callable() {
            vars = vars.call0()?;
        }
        let mut variables = Vec::new();
        let mut values = Vec::new();
        for (k, item) in vars.try_iter().map_err(|_| bad("`variables` is not a list".into()))?.enumerate() {
            let item = item?;
            let fields: Vec<Bound<'_, PyAny>> = match item.downcast::<PyTuple>() {
                Ok(t) => t.iter().collect(),
                Err(_) => match item.extract::<Vec<Bound<'_, PyAny>>>() {
                    Ok(v) => v,
                    Err(_) => return Err(bad(format!("variable {k} is not a tuple (name, causality, unit, description, start)"))),
                },
            };
            if fields.len() < 2 || fields.len() > 5 {
                return Err(bad(format!("variable {k} has {} fields; give (name, causality[, unit[, description[, start]]])", fields.len())));
            }
            let name: String = fields[0].extract().map_err(|_| bad(format!("variable {k}: the name is not a string")))?;
            let c: String = fields[1].extract().map_err(|_| bad(format!("variable `{name}`: the causality is not a string")))?;
            let c = causality(&c).ok_or_else(|| bad(format!("variable `{name}`: causality `{c}` is not one of parameter, input, output, local")))?;
            let text = |i: usize| -> PyResult<String> {
                match fields.get(i) {
                    None => Ok(String::new()),
                    Some(f) if f.is_none() => Ok(String::new()),
                    Some(f) => f.extract().map_err(|_| bad(format!("variable `{name}`: field {i} is not a string"))),
                }
            };
            let (unit, description) = (text(2)?, text(3)?);
            let start = match fields.get(4) {
                Some(f) if !f.is_none() => f.extract::<f64>().map_err(|_| bad(format!("variable `{name}`: the start value is not a number")))?,
                _ => 0.0,
            };
            if variables.iter().any(|v: &Variable| v.name == name) {
                return Err(bad(format!("two variables are named `{name}`")));
            }
            variables.push(Variable::new(&name, k as ValueRef, c, &unit, &description));
            values.push(start);
        }
        if !b.hasattr("do_step")? {
            return Err(bad("it has no method `do_step(t, dt, inputs, derivatives)`".into()));
        }
        let flag = |name: &str| -> PyResult<bool> { if b.hasattr(name)? { b.getattr(name)?.is_truthy() } else { Ok(false) } };
        let derivatives = flag("accepts_input_derivatives")?;
        let (has_save, has_restore) = (b.hasattr("save")?, b.hasattr("restore")?);
        if has_save != has_restore {
            return Err(bad("it has one of `save` and `restore` but not the other: give both, or neither".into()));
        }
        let n = values.len();
        Ok(Self {
            slot: slot.into(),
            label,
            obj,
            variables,
            values,
            slopes: vec![0.0; n],
            derivatives,
            saves: has_save,
            initialized: false,
            errors,
        })
    }

    /// A failure of the object's `what`: kept for the Python side, and as the
    /// component's error (a failed step where `time` is given).
    fn failed(&self, py: Python<'_>, what: &str, time: Option<f64>, e: PyErr) -> ComponentError {
        let ty = e.get_type(py).name().map(|n| n.to_string()).unwrap_or_else(|_| "Exception".into());
        let message = format!("{}: `{what}` raised {ty}: {}", self.label, e.value(py));
        if let Ok(mut slot) = self.errors.lock() {
            slot.get_or_insert(e);
        }
        match time {
            Some(time) => ComponentError::StepFailed { component: self.slot.clone(), time, message },
            None => ComponentError::Failed { component: self.slot.clone(), message },
        }
    }

    fn protocol(&self, message: String, time: Option<f64>) -> ComponentError {
        let message = format!("{}: {message}", self.label);
        match time {
            Some(time) => ComponentError::StepFailed { component: self.slot.clone(), time, message },
            None => ComponentError::Failed { component: self.slot.clone(), message },
        }
    }

    /// The values of the inputs (or of the inputs' derivatives) by name.
    fn by_name<'py>(&self, py: Python<'py>, of: &[f64]) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (v, x) in self.variables.iter().zip(of) {
            if v.causality == Causality::Input {
                d.set_item(&v.name, *x)?;
            }
        }
        Ok(d)
    }

    /// Takes the outputs a call returned: None, or a mapping of output and local names
    /// to numbers.
    fn take(&mut self, what: &str, time: Option<f64>, returned: &Bound<'_, PyAny>) -> Result<(), ComponentError> {
        if returned.is_none() {
            return Ok(());
        }
        let Ok(d) = returned.downcast::<PyDict>() else {
            return Err(self.protocol(format!("`{what}` returned {}, not a dict of outputs (or None)", returned.get_type().name().map(|n| n.to_string()).unwrap_or_default()), time));
        };
        for (k, v) in d.iter() {
            let name: String = k.extract().map_err(|_| self.protocol(format!("`{what}` returned a key that is not a string: {k}"), time))?;
            let i = self.variables.iter().position(|x| x.name == name).ok_or_else(|| {
                self.protocol(format!("`{what}` returned `{name}`, which is not one of its variables"), time)
            })?;
            if !matches!(self.variables[i].causality, Causality::Output | Causality::Local) {
                return Err(self.protocol(format!("`{what}` returned `{name}`, which is not an output or a local"), time));
            }
            let x: f64 = v.extract().map_err(|_| self.protocol(format!("`{what}` returned `{name}` = {v}, not a number"), time))?;
            self.values[i] = x;
        }
        Ok(())
    }

    fn index(&self, vr: ValueRef) -> Result<usize, ComponentError> {
        let i = vr as usize;
        if i < self.variables.len() {
            Ok(i)
        } else {
            Err(ComponentError::BadAccess { component: self.slot.clone(), value_ref: vr, reason: "does not exist".into() })
        }
    }
}

impl Component for PyComponent {
    fn instance_name(&self) -> &str {
        &self.slot
    }

    fn variables(&self) -> &[Variable] {
        &self.variables
    }

    fn set_real(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        let i = self.index(vr)?;
        match self.variables[i].causality {
            Causality::Input => {
                self.values[i] = value;
                self.slopes[i] = 0.0;
                Ok(())
            }
            Causality::Parameter if !self.initialized => Python::with_gil(|py| {
                let b = self.obj.bind(py);
                if !b.hasattr("set_parameter").unwrap_or(false) {
                    return Err(ComponentError::Unsupported { component: self.slot.clone(), what: format!("setting parameter `{}` (it has no `set_parameter`)", self.variables[i].name) });
                }
                b.call_method1("set_parameter", (self.variables[i].name.as_str(), value)).map_err(|e| self.failed(py, "set_parameter", None, e))?;
                self.values[i] = value;
                Ok(())
            }),
            _ => Err(ComponentError::BadAccess { component: self.slot.clone(), value_ref: vr, reason: "is not settable".into() }),
        }
    }

    fn get_real(&mut self, vr: ValueRef) -> Result<f64, ComponentError> {
        Ok(self.values[self.index(vr)?])
    }

    fn accepts_input_derivatives(&self) -> bool {
        self.derivatives
    }

    fn set_real_input_derivative(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        let i = self.index(vr)?;
        if !self.derivatives {
            return Err(ComponentError::Unsupported { component: self.slot.clone(), what: format!("input derivatives (value reference {vr})") });
        }
        if self.variables[i].causality != Causality::Input {
            return Err(ComponentError::BadAccess { component: self.slot.clone(), value_ref: vr, reason: "is not an input".into() });
        }
        self.slopes[i] = value;
        Ok(())
    }

    fn enter_initialization(&mut self, start_time: f64) -> Result<(), ComponentError> {
        Python::with_gil(|py| {
            let b = self.obj.bind(py);
            if !b.hasattr("enter_initialization").unwrap_or(false) {
                return Ok(());
            }
            let r = b.call_method1("enter_initialization", (start_time,)).map_err(|e| self.failed(py, "enter_initialization", None, e))?;
            self.take("enter_initialization", None, &r)
        })
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), ComponentError> {
        Python::with_gil(|py| {
            let b = self.obj.bind(py);
            if b.hasattr("initialize").unwrap_or(false) {
                let inputs = self.by_name(py, &self.values).map_err(|e| self.failed(py, "initialize", None, e))?;
                let r = b.call_method1("initialize", (start_time, inputs)).map_err(|e| self.failed(py, "initialize", None, e))?;
                self.take("initialize", None, &r)?;
            }
            self.initialized = true;
            Ok(())
        })
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<(), ComponentError> {
        Python::with_gil(|py| {
            let inputs = self.by_name(py, &self.values).map_err(|e| self.failed(py, "do_step", Some(t), e))?;
            let slopes = self.by_name(py, &self.slopes).map_err(|e| self.failed(py, "do_step", Some(t), e))?;
            let r = self.obj.bind(py).call_method1("do_step", (t, dt, inputs, slopes)).map_err(|e| self.failed(py, "do_step", Some(t), e))?;
            self.take("do_step", Some(t), &r)
        })?;
        // The inputs now stand at the end of the step, as the built-in components' do.
        for (k, v) in self.variables.iter().enumerate() {
            if v.causality == Causality::Input && self.slopes[k] != 0.0 {
                self.values[k] += self.slopes[k] * dt;
                self.slopes[k] = 0.0;
            }
        }
        Ok(())
    }

    fn can_save_state(&self) -> bool {
        self.saves
    }

    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        if !self.saves {
            return Err(ComponentError::Unsupported { component: self.slot.clone(), what: "saving its state (it has no `save` and `restore`)".into() });
        }
        Python::with_gil(|py| {
            let state = self.obj.bind(py).call_method0("save").map_err(|e| self.failed(py, "save", None, e))?;
            Ok(SavedState::new(Saved { state: state.unbind(), values: self.values.clone(), slopes: self.slopes.clone() }))
        })
    }

    fn restore_state(&mut self, state: &SavedState) -> Result<(), ComponentError> {
        let s = state.downcast_ref::<Saved>().ok_or_else(|| self.protocol("restore_state: not a state of this component".into(), None))?;
        Python::with_gil(|py| {
            let st = s.state.clone_ref(py);
            self.obj.bind(py).call_method1("restore", (st,)).map_err(|e| self.failed(py, "restore", None, e))?;
            Ok::<(), ComponentError>(())
        })?;
        self.values.clone_from(&s.values);
        self.slopes.clone_from(&s.slopes);
        Ok(())
    }
}
