//! The time series of a run: its rows in memory ([`Record`], what
//! [`crate::run::run`] returns) or read back from a run's `timeseries.csv`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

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
