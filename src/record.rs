//! The time series of a run (the rows of its `timeseries.csv`).

use std::path::Path;

use anyhow::Result;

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
