//! A set of components and the named connections between them.

use crate::component::{Causality, Component, ValueRef};
use crate::error::CouplingError;

/// One end of a connection: a variable of a component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Port {
    /// Index of the component in the system.
    pub component: usize,
    /// The variable's value reference.
    pub value_ref: ValueRef,
}

/// An output connected to an input, FMI/SSP style.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// The output.
    pub from: Port,
    /// The input.
    pub to: Port,
    /// `component.variable` of the output, for messages.
    pub from_name: String,
    /// `component.variable` of the input.
    pub to_name: String,
}

/// Components and their connections.
#[derive(Default)]
pub struct System {
    components: Vec<Box<dyn Component>>,
    connections: Vec<Connection>,
}

impl System {
    /// An empty system.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a component; its instance name must be unique. Returns its index.
    pub fn add(&mut self, component: Box<dyn Component>) -> Result<usize, CouplingError> {
        if self.index_of(component.instance_name()).is_some() {
            return Err(CouplingError::Configuration(format!(
                "two components are named `{}`",
                component.instance_name()
            )));
        }
        self.components.push(component);
        Ok(self.components.len() - 1)
    }

    /// The index of the component named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.instance_name() == name)
    }

    /// The components.
    pub fn components(&self) -> &[Box<dyn Component>] {
        &self.components
    }

    /// One component, mutably.
    pub fn component_mut(&mut self, index: usize) -> &mut dyn Component {
        self.components[index].as_mut()
    }

    /// The connections.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// Resolves `component.variable` to a port.
    pub fn port(&self, path: &str) -> Result<(Port, Causality), String> {
        let (c, v) = path.split_once('.').ok_or_else(|| format!("`{path}` is not of the form component.variable"))?;
        let ci = self.index_of(c).ok_or_else(|| {
            let names: Vec<_> = self.components.iter().map(|c| c.instance_name().to_string()).collect();
            format!("no component `{c}` (there are: {})", names.join(", "))
        })?;
        let comp = &self.components[ci];
        let var = comp.variables().iter().find(|x| x.name == v).ok_or_else(|| {
            if let Some(ty) = comp.non_real_variable_type(v) {
                return format!(
                    "variable `{v}` of component `{c}` is of type {ty}: only real (FMI 2.0 Real, FMI 3.0 Float64) variables can be connected"
                );
            }
            let names: Vec<_> = comp.variables().iter().map(|x| x.name.clone()).collect();
            format!("component `{c}` has no variable `{v}` (it has: {})", names.join(", "))
        })?;
        Ok((Port { component: ci, value_ref: var.value_ref }, var.causality))
    }

    /// Connects output `from` to input `to`, both written `component.variable`.
    pub fn connect(&mut self, from: &str, to: &str) -> Result<(), CouplingError> {
        let bad = |reason: String| CouplingError::BadConnection { from: from.into(), to: to.into(), reason };
        let (pf, cf) = self.port(from).map_err(bad)?;
        let (pt, ct) = self.port(to).map_err(bad)?;
        if !matches!(cf, Causality::Output | Causality::Local) {
            return Err(bad(format!("`{from}` is not an output")));
        }
        if ct != Causality::Input {
            return Err(bad(format!("`{to}` is not an input")));
        }
        if pf.component == pt.component {
            return Err(bad("a component cannot feed itself".into()));
        }
        if self.connections.iter().any(|c| c.to == pt) {
            return Err(bad(format!("`{to}` is already connected")));
        }
        self.connections.push(Connection { from: pf, to: pt, from_name: from.into(), to_name: to.into() });
        Ok(())
    }

    /// Reads `component.variable`.
    pub fn get(&mut self, path: &str) -> Result<f64, CouplingError> {
        let (p, _) = self.port(path).map_err(CouplingError::Configuration)?;
        Ok(self.components[p.component].get_real(p.value_ref)?)
    }

    /// Reads a port.
    pub fn get_port(&mut self, p: Port) -> Result<f64, CouplingError> {
        Ok(self.components[p.component].get_real(p.value_ref)?)
    }
}
