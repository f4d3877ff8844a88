//! A prescribed time series as a component: each chosen column of a table becomes an
//! output, interpolated linearly in time. It drives another component's input (for
//! example a measured or synthetic `Q_fluid` into the structure).

use crate::component::{Causality, Component, SavedState, ValueRef, Variable};
use crate::error::ComponentError;

/// A table of signals over time, played back as outputs.
#[derive(Debug, Clone)]
pub struct SignalTable {
    name: String,
    t: Vec<f64>,
    columns: Vec<Vec<f64>>,
    variables: Vec<Variable>,
    now: f64,
}

impl SignalTable {
    /// A table from memory: `t` strictly increasing, one output per `(name, values)`.
    pub fn new(name: &str, t: Vec<f64>, outputs: Vec<(String, Vec<f64>)>) -> Result<Self, ComponentError> {
        let fail = |m: String| ComponentError::Failed { component: name.into(), message: m };
        if t.len() < 2 {
            return Err(fail("a signal table needs at least two rows".into()));
        }
        if let Some(i) = (1..t.len()).find(|&i| !(t[i] > t[i - 1])) {
            return Err(fail(format!("time does not increase at row {}", i + 1)));
        }
        let mut variables = Vec::new();
        let mut columns = Vec::new();
        for (i, (n, v)) in outputs.into_iter().enumerate() {
            if v.len() != t.len() {
                return Err(fail(format!("column `{n}` has {} rows, time has {}", v.len(), t.len())));
            }
            variables.push(Variable::new(&n, i as ValueRef, Causality::Output, "", "tabulated signal"));
            columns.push(v);
        }
        Ok(Self { name: name.into(), t, columns, variables, now: 0.0 })
    }

    fn value(&self, k: usize, t: f64) -> f64 {
        let (ts, v) = (&self.t, &self.columns[k]);
        let n = ts.len();
        if t <= ts[0] {
            return v[0];
        }
        if t >= ts[n - 1] {
            return v[n - 1];
        }
        let i = ts.partition_point(|&x| x <= t) - 1;
        let s = (t - ts[i]) / (ts[i + 1] - ts[i]);
        v[i] + s * (v[i + 1] - v[i])
    }
}

impl Component for SignalTable {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn set_real(&mut self, vr: ValueRef, _value: f64) -> Result<(), ComponentError> {
        Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "is a tabulated output".into() })
    }
    fn get_real(&mut self, vr: ValueRef) -> Result<f64, ComponentError> {
        if (vr as usize) < self.columns.len() {
            Ok(self.value(vr as usize, self.now))
        } else {
            Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "does not exist".into() })
        }
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), ComponentError> {
        self.now = start_time;
        Ok(())
    }
    fn do_step(&mut self, t: f64, dt: f64) -> Result<(), ComponentError> {
        self.now = t + dt;
        Ok(())
    }
    fn can_save_state(&self) -> bool {
        true
    }
    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        Ok(SavedState::new(self.now))
    }
    fn restore_state(&mut self, state: &SavedState) -> Result<(), ComponentError> {
        self.now = *state.downcast_ref::<f64>().ok_or_else(|| ComponentError::Failed {
            component: self.name.clone(),
            message: "restore_state: not a state of this component".into(),
        })?;
        Ok(())
    }
    fn serialize_state(&mut self, state: &SavedState) -> Result<Vec<u8>, ComponentError> {
        let now = state.downcast_ref::<f64>().ok_or_else(|| ComponentError::Failed {
            component: self.name.clone(),
            message: "serialize_state: not a state of this component".into(),
        })?;
        Ok(now.to_bits().to_le_bytes().to_vec())
    }
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, ComponentError> {
        let b: [u8; 8] = bytes.try_into().map_err(|_| ComponentError::Failed {
            component: self.name.clone(),
            message: format!("deserialize_state: expected 8 bytes, got {}", bytes.len()),
        })?;
        Ok(SavedState::new(f64::from_bits(u64::from_le_bytes(b))))
    }
}
