//! The time series of a run: its rows in memory ([`Record`], what
//! [`crate::run::run`] returns) or read back from a run's `timeseries.csv`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use slosh_coupler::interface::{self, InterfaceVariable};

/// A column of a run's `timeseries.csv`, in file order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Column {
    /// Time [s].
    Time,
    /// The structure's moving-mass position [m].
    Xi,
    /// The structure's roll angle [rad].
    Phi,
    /// Its roll rate [rad/s].
    PhiDot,
    /// Its roll acceleration [rad/s^2].
    PhiDdot,
    /// The liquid's moment as the structure received it [N m] (0 without a liquid).
    QFluid,
    /// Coupling iterations of the step.
    Iterations,
    /// The step's last coupling residual.
    Residual,
    /// The work of the moment on the roll, as the structure integrates it [J].
    WorkStructure,
    /// The same work, as the master integrates it at the interface [J].
    WorkInterface,
    /// 1 when the step's coupling converged, else 0.
    Converged,
}

impl Column {
    /// Every column, in file order.
    pub const ALL: [Column; 11] = [
        Column::Time,
        Column::Xi,
        Column::Phi,
        Column::PhiDot,
        Column::PhiDdot,
        Column::QFluid,
        Column::Iterations,
        Column::Residual,
        Column::WorkStructure,
        Column::WorkInterface,
        Column::Converged,
    ];

    /// Its header in `timeseries.csv`. A column read from the structure is named after
    /// its interface variable ([`InterfaceVariable::column_name`], checked in this
    /// module's tests) except the structure's work, whose name says which side
    /// integrates it.
    pub const fn name(self) -> &'static str {
        match self {
            Column::Time => "t_s",
            Column::Xi => "xi_m",
            Column::Phi => "phi_rad",
            Column::PhiDot => "phi_dot_rad_s",
            Column::PhiDdot => "phi_ddot_rad_s2",
            Column::QFluid => "q_fluid_nm",
            Column::Iterations => "iterations",
            Column::Residual => "residual",
            Column::WorkStructure => "work_structure_j",
            Column::WorkInterface => "work_interface_j",
            Column::Converged => "converged",
        }
    }

    /// The structure's variable the column is read from, if it is one.
    pub const fn structure_variable(self) -> Option<InterfaceVariable> {
        match self {
            Column::Xi => Some(interface::XI),
            Column::Phi => Some(interface::PHI),
            Column::PhiDot => Some(interface::PHI_DOT),
            Column::PhiDdot => Some(interface::PHI_DDOT),
            Column::QFluid => Some(interface::Q_FLUID),
            Column::WorkStructure => Some(interface::WORK_FLUID),
            _ => None,
        }
    }

    /// Its place in a row.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// Named columns of numbers, one value per row: a run's `timeseries.csv` (the columns
/// of [`crate::run::COLUMNS`]) or `coupling.csv` ([`crate::run::COUPLING_COLUMNS`]),
/// kept in memory as the run writes them (the values the file reads back to: every
/// number is written as its shortest round-trip text, a missing one is NaN).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    /// The file it was read from (for messages).
    source: Option<PathBuf>,
}

impl Record {
    /// An empty record of these columns.
    pub fn new(names: &[&str]) -> Self {
        Self { names: names.iter().map(|n| n.to_string()).collect(), columns: vec![Vec::new(); names.len()], source: None }
    }

    /// Reads every column of a CSV file written by a run (an empty or unreadable cell
    /// is NaN).
    pub fn read_csv(path: &Path) -> Result<Self> {
        let mut rdr = csv::Reader::from_path(path).map_err(|e| anyhow::anyhow!("`{}`: {e}", path.display()))?;
        let names: Vec<String> = rdr.headers()?.iter().map(str::to_string).collect();
        let mut columns = vec![Vec::new(); names.len()];
        for r in rdr.records() {
            let r = r?;
            for (k, c) in columns.iter_mut().enumerate() {
                c.push(r.get(k).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN));
            }
        }
        Ok(Self { names, columns, source: Some(path.to_path_buf()) })
    }

    /// Appends a row (its values in the order of the columns).
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.columns.len(), "a row of {} values for {} columns", row.len(), self.columns.len());
        for (c, x) in self.columns.iter_mut().zip(row) {
            c.push(*x);
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The column `name`.
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        match self.names.iter().position(|n| n == name) {
            Some(i) => Ok(&self.columns[i]),
            None => match &self.source {
                Some(p) => bail!("`{}` has no column `{name}`", p.display()),
                None => bail!("the record has no column `{name}`"),
            },
        }
    }

    /// The column `c` of a `timeseries.csv` record.
    pub fn series(&self, c: Column) -> Result<&[f64]> {
        self.column(c.name())
    }

    /// The columns `names`, copied.
    pub fn columns(&self, names: &[&str]) -> Result<Vec<Vec<f64>>> {
        names.iter().map(|n| self.column(n).map(<[f64]>::to_vec)).collect()
    }
}

/// Reads named numeric columns of a CSV file written by a run (an empty or unreadable
/// cell is NaN).
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| anyhow::anyhow!("`{}`: {e}", path.display()))?;
    let h = rdr.headers()?.clone();
    let idx = names
        .iter()
        .map(|n| h.iter().position(|x| x == *n).ok_or_else(|| anyhow::anyhow!("`{}` has no column `{n}`", path.display())))
        .collect::<Result<Vec<_>>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for r in rdr.records() {
        let r = r?;
        for (k, &i) in idx.iter().enumerate() {
            out[k].push(r[i].parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    Ok(out)
}

/// The header names of `columns`.
pub fn names(columns: &[Column]) -> Vec<&'static str> {
    columns.iter().map(|c| c.name()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_read_from_the_structure_are_named_after_its_variables() {
        for (k, c) in Column::ALL.iter().enumerate() {
            assert_eq!(c.index(), k);
            if let Some(v) = c.structure_variable() {
                if *c != Column::WorkStructure {
                    assert_eq!(c.name(), v.column_name(), "{c:?}");
                }
            }
        }
        assert_eq!(crate::run::COLUMNS.to_vec(), names(&Column::ALL));
    }
}
