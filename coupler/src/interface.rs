//! The names and units of the variables the tank's two components exchange: the roll
//! kinematics a liquid takes in and the moment it gives back, and what a structure
//! reports beside them.
//!
//! A naming convention, not physics: the core never reads these. The liquids and the
//! structures declare their variables from these constants, the FMUs export them under
//! the same names, and the application connects components and names its output
//! columns by them, so a name is spelled in one place.

use crate::{Causality, ValueRef, Variable};

/// One variable of the interface: its name and its SI unit in FMI's notation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InterfaceVariable {
    /// The variable's name, as components declare it.
    pub name: &'static str,
    /// Its SI unit (`"rad"`, `"N.m"`, ...).
    pub unit: &'static str,
}

impl InterfaceVariable {
    /// This variable as a component's [`Variable`] at value reference `vr`.
    pub fn variable(&self, vr: ValueRef, causality: Causality, description: &str) -> Variable {
        Variable::new(self.name, vr, causality, self.unit, description)
    }

    /// The header a time-series file gives it: the name in lower case, an underscore,
    /// then the unit in lower case with `.` dropped and `/` written `_` (`Q_fluid` in
    /// N.m is `q_fluid_nm`, `phi_dot` in rad/s is `phi_dot_rad_s`).
    pub fn column_name(&self) -> String {
        let unit: String = self.unit.chars().filter(|&c| c != '.').map(|c| if c == '/' { '_' } else { c.to_ascii_lowercase() }).collect();
        if unit.is_empty() {
            self.name.to_ascii_lowercase()
        } else {
            format!("{}_{unit}", self.name.to_ascii_lowercase())
        }
    }

    /// `component.name`, the path a system's ports are looked up by.
    pub fn path(&self, component: &str) -> String {
        format!("{component}.{}", self.name)
    }
}

/// The roll angle of the tank, counter-clockwise positive [rad].
pub const PHI: InterfaceVariable = InterfaceVariable { name: "phi", unit: "rad" };
/// The roll rate [rad/s].
pub const PHI_DOT: InterfaceVariable = InterfaceVariable { name: "phi_dot", unit: "rad/s" };
/// The roll acceleration [rad/s^2].
pub const PHI_DDOT: InterfaceVariable = InterfaceVariable { name: "phi_ddot", unit: "rad/s2" };
/// The moment of the liquid on the tank about the roll axis [N m].
pub const Q_FLUID: InterfaceVariable = InterfaceVariable { name: "Q_fluid", unit: "N.m" };
/// The position of the structure's moving mass along its rail [m].
pub const XI: InterfaceVariable = InterfaceVariable { name: "xi", unit: "m" };
/// The velocity of the moving mass [m/s].
pub const XI_DOT: InterfaceVariable = InterfaceVariable { name: "xi_dot", unit: "m/s" };
/// The work of `Q_fluid` on the roll since the start, as the component declaring it
/// integrates it [J].
pub const WORK_FLUID: InterfaceVariable = InterfaceVariable { name: "work_fluid", unit: "J" };

/// The roll kinematics a liquid takes as inputs, in value-reference order (0, 1, 2).
pub const ROLL_INPUTS: [InterfaceVariable; 3] = [PHI, PHI_DOT, PHI_DDOT];

/// The outputs a structure gives the liquid and the record, in value-reference order
/// after its input [`Q_FLUID`].
pub const STRUCTURE_OUTPUTS: [InterfaceVariable; 5] = [PHI, PHI_DOT, PHI_DDOT, XI, XI_DOT];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_follow_name_and_unit() {
        assert_eq!(Q_FLUID.column_name(), "q_fluid_nm");
        assert_eq!(PHI_DOT.column_name(), "phi_dot_rad_s");
        assert_eq!(PHI_DDOT.column_name(), "phi_ddot_rad_s2");
        assert_eq!(XI.column_name(), "xi_m");
        assert_eq!(InterfaceVariable { name: "n", unit: "" }.column_name(), "n");
        assert_eq!(PHI.path("structure"), "structure.phi");
    }
}
