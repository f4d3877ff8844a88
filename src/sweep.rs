//! `slosh sweep`: a parameter study. One run of a case per value of one case key, and
//! the figures a user compares across them: the windowed maxima of |phi|, the RMS
//! difference from the measured roll, the coupling's iterations and energy balance,
//! particle count and wall time.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::record::Column;
use crate::case::Case;
use crate::plot;
use crate::reference::RollHistory;
use crate::run::{self, Summary};

/// One point of a sweep: its value and what its run gave.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Point {
    /// The value as given (JSON text or a bare string).
    pub value: String,
    /// The run's output folder.
    pub dir: PathBuf,
    /// `completed`, or `failed` with [`Point::error`].
    pub status: String,
    /// Max |phi| over 0-20 s, 0-30 s and the whole run [deg] (None when not reached).
    pub max_abs_phi_deg: [Option<f64>; 3],
    /// RMS difference from the case's measured roll over 0-30 s [deg].
    pub rms_vs_measured_deg: Option<f64>,
    /// Mean coupling iterations per step.
    pub mean_iterations: Option<f64>,
    /// Interface work, fluid side minus structure side [J].
    pub interface_work_difference_j: Option<f64>,
    /// Fluid particles (SPH only).
    pub particles: Option<u64>,
    /// Simulated end time reached [s].
    pub end_time_s: Option<f64>,
    /// Wall time [s].
    pub wall_time_s: Option<f64>,
    /// The run's error, for a failed point.
    pub error: Option<String>,
}

/// Splits `a,b,c` at the commas outside brackets, braces and quotes, so JSON objects
/// and arrays can be values: `12,{"particles_across_depth": 16},"x,y"`.
pub fn split_values(list: &str) -> Result<Vec<String>> {
    let mut out = Vec::new();
    let (mut depth, mut in_str, mut escaped) = (0i32, false, false);
    let mut cur = String::new();
    for ch in list.chars() {
        if in_str {
            cur.push(ch);
            match (escaped, ch) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_str = false,
                _ => {}
            }
            continue;
        }
        match ch {
            '"' => in_str = true,
            '{' | '[' => depth += 1,
            '}' | ']' => {
                depth -= 1;
                if depth < 0 {
                    bail!("--values `{list}`: unbalanced `{ch}`");
                }
            }
            ',' if depth == 0 => {
                out.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    if in_str || depth != 0 {
        bail!("--values `{list}`: unterminated string, bracket or brace");
    }
    out.push(cur.trim().to_string());
    if let Some(k) = out.iter().position(String::is_empty) {
        bail!("--values `{list}`: value {} is empty", k + 1);
    }
    Ok(out)
}

/// A folder name for a value: its characters that are safe in a path, at most 40.
fn slug(value: &str) -> String {
    let s: String = value
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') { c } else { '_' })
        .collect::<String>()
        .trim_matches('_')
        .chars()
        .take(40)
        .collect();
    if s.is_empty() {
        "value".into()
    } else {
        s
    }
}

/// The run folders' names, `NN_<value>`. When every value is a JSON object, only the
/// members that differ between them name the folder (`B_phi_0.2_K_df_0.68`, in key
/// order), so
/// objects that share a long common part keep apart.
pub fn folder_names(values: &[String]) -> Vec<String> {
    let parsed: Vec<Option<serde_json::Map<String, serde_json::Value>>> =
        values.iter().map(|v| serde_json::from_str::<serde_json::Value>(v).ok().and_then(|j| j.as_object().cloned())).collect();
    let objects: Option<Vec<_>> = parsed.into_iter().collect();
    values
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let name = match &objects {
                Some(objs) if objs.len() > 1 => {
                    let differ = |key: &String| objs.iter().any(|o| o.get(key) != objs[k].get(key));
                    let parts: Vec<String> = objs[k].iter().filter(|(key, _)| differ(key)).map(|(key, val)| format!("{key}_{val}")).collect();
                    slug(&parts.join("_"))
                }
                _ => slug(v),
            };
            format!("{:02}_{name}", k + 1)
        })
        .collect()
}

/// Loads the case once per value (`param=value` after `overrides`). Every point is
/// checked before any runs, so a bad value costs no run time; the error names it.
pub fn cases(case_file: &Path, overrides: &[String], param: &str, values: &[String]) -> Result<Vec<Case>> {
    if param.is_empty() || param.contains('=') {
        bail!("--param `{param}` must be a case key such as `structure.params.K_df`");
    }
    values
        .iter()
        .map(|v| {
            let mut o = overrides.to_vec();
            o.push(format!("{param}={v}"));
            Case::load_with(case_file, &o).with_context(|| format!("sweep point `{param}` = {v}"))
        })
        .collect()
}

/// A point from its run's summary (none: the run left none).
fn point_from_summary(value: &str, dir: &Path, s: Option<&Summary>, error: Option<String>) -> Point {
    let m = s.and_then(|s| s.max_abs_phi_deg.clone()).unwrap_or_default();
    Point {
        value: value.to_string(),
        dir: dir.to_path_buf(),
        status: if error.is_some() { "failed".into() } else { s.map_or("completed", |s| s.status.as_str()).to_string() },
        max_abs_phi_deg: [m.w0_20, m.w0_30, m.all],
        rms_vs_measured_deg: s.and_then(|s| s.reference.as_ref()).and_then(|r| r.rms_error_deg.value),
        mean_iterations: s.and_then(|s| s.coupling.as_ref()).map(|c| c.mean_iterations).filter(|x| x.is_finite()),
        interface_work_difference_j: s.and_then(|s| s.interface_work_j.as_ref()).and_then(|w| w.difference),
        particles: s.and_then(|s| s.fluid.clone().flatten()).map(|f| f.particles),
        end_time_s: s.map(|s| s.end_time_s).filter(|x| x.is_finite()),
        wall_time_s: s.map(|s| s.wall_time_s).filter(|x| x.is_finite()),
        error,
    }
}

/// Runs every point into `out/NN_<value>/`, then writes `sweep.csv`, `sweep.json`,
/// `sweep.md` and `roll_all.png` (every run's roll with the measured one). A point
/// whose run fails is recorded with its error, and the sweep goes on; the outputs
/// are written before the failure is reported.
pub fn sweep(cases: &[Case], param: &str, values: &[String], out: &Path, progress: bool) -> Result<Vec<Point>> {
    // The study's folder is its alone while it runs.
    let _hold = crate::lock::hold(out)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let mut points = Vec::new();
    let mut histories = Vec::new();
    let names = folder_names(values);
    for (k, (case, value)) in cases.iter().zip(values).enumerate() {
        let dir = out.join(&names[k]);
        eprintln!("sweep: {param} = {value} ({} of {})", k + 1, values.len());
        let (point, record) = match run::attempt(case, &dir, &run::study_options(case, progress)) {
            Ok(r) => {
                // A run that fails after its first step still has its summary and rows so far.
                let error = r.failure.as_ref().map(|e| format!("{e:#}"));
                if let Some(msg) = &error {
                    eprintln!("sweep: {param} = {value} failed: {msg}");
                }
                (point_from_summary(value, &dir, Some(&r.summary), error), r.record)
            }
            Err(e) => {
                let msg = format!("{e:#}");
                eprintln!("sweep: {param} = {value} failed: {msg}");
                // One that fails before (or at) its start may have written its summary.
                let s = Summary::in_folder(&dir);
                (point_from_summary(value, &dir, s.as_ref(), Some(msg)), None)
            }
        };
        if let Some(rec) = record {
            let c = rec.columns(&[Column::Time.name(), Column::Phi.name()])?;
            let deg: Vec<f64> = c[1].iter().map(|p| p.to_degrees()).collect();
            histories.push((format!("{param} = {value}"), c[0].clone(), deg));
        }
        points.push(point);
    }
    write_outputs(&cases[0], param, &points, &histories, out)?;
    let failed: Vec<&str> = points.iter().filter(|p| p.error.is_some()).map(|p| p.value.as_str()).collect();
    if !failed.is_empty() {
        bail!("{} of {} sweep points failed ({param} = {}); the others' figures are in `{}`", failed.len(), points.len(), failed.join(", "), out.display());
    }
    Ok(points)
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}")).unwrap_or_else(|| "-".into())
}

/// The sweep as a Markdown table, with the measured maxima when the case has a reference.
pub fn markdown(param: &str, points: &[Point], measured: Option<[Option<f64>; 3]>) -> String {
    let mut s = format!(
        "| {param} | status | max phi 0-20 [deg] | 0-30 | whole run | RMS vs measured 0-30 [deg] | mean iterations | interface work difference [J] | particles | wall [s] |\n|---|---|---|---|---|---|---|---|---|---|\n"
    );
    if let Some(m) = measured {
        s += &format!("| measured | - | {} | {} | {} | - | - | - | - | - |\n", cell(m[0], 2), cell(m[1], 2), cell(m[2], 2));
    }
    for p in points {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            p.value,
            p.status,
            cell(p.max_abs_phi_deg[0], 2),
            cell(p.max_abs_phi_deg[1], 2),
            cell(p.max_abs_phi_deg[2], 2),
            cell(p.rms_vs_measured_deg, 2),
            cell(p.mean_iterations, 2),
            p.interface_work_difference_j.map(|x| format!("{x:.3e}")).unwrap_or_else(|| "-".into()),
            p.particles.map(|n| n.to_string()).unwrap_or_else(|| "-".into()),
            cell(p.wall_time_s, 1),
        );
    }
    s
}

fn write_outputs(case: &Case, param: &str, points: &[Point], histories: &[(String, Vec<f64>, Vec<f64>)], out: &Path) -> Result<()> {
    let reference = case.reference.as_ref().map(|cfg| RollHistory::load(case, cfg).map(|h| (cfg, h))).transpose()?;
    let t_end = case.end_time;
    // The measured maxima over the windows the runs reach.
    let within = |w: f64, h: &RollHistory| (w <= t_end + 1e-9).then(|| h.max_abs(w));
    let measured = reference.as_ref().map(|(_, h)| [within(20.0, h), within(30.0, h), Some(h.max_abs(t_end))]);

    let csv_path = out.join("sweep.csv");
    let mut w = csv::Writer::from_path(&csv_path).with_context(|| format!("cannot write `{}`", csv_path.display()))?;
    w.write_record([
        "value",
        "status",
        "max_abs_phi_deg_0_20",
        "max_abs_phi_deg_0_30",
        "max_abs_phi_deg_all",
        "rms_vs_measured_deg_0_30",
        "mean_iterations",
        "interface_work_difference_j",
        "particles",
        "end_time_s",
        "wall_time_s",
        "dir",
        "error",
    ])?;
    let o = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for p in points {
        w.write_record([
            p.value.clone(),
            p.status.clone(),
            o(p.max_abs_phi_deg[0]),
            o(p.max_abs_phi_deg[1]),
            o(p.max_abs_phi_deg[2]),
            o(p.rms_vs_measured_deg),
            o(p.mean_iterations),
            o(p.interface_work_difference_j),
            p.particles.map(|n| n.to_string()).unwrap_or_default(),
            o(p.end_time_s),
            o(p.wall_time_s),
            p.dir.display().to_string(),
            p.error.clone().unwrap_or_default(),
        ])?;
    }
    w.flush()?;

    let json = serde_json::json!({
        "case": case.name,
        "param": param,
        "measured_max_abs_phi_deg": measured.map(|m| serde_json::json!({ "0-20": m[0], "0-30": m[1], "all": m[2] })),
        "points": points,
    });
    std::fs::write(out.join("sweep.json"), serde_json::to_string_pretty(&json)? + "\n")?;
    let md = markdown(param, points, measured);
    std::fs::write(out.join("sweep.md"), &md)?;
    println!("{md}");

    if !histories.is_empty() {
        let runs: Vec<(&str, &[f64], &[f64])> = histories.iter().map(|h| (h.0.as_str(), h.1.as_slice(), h.2.as_slice())).collect();
        let refs = reference.as_ref().map(|(cfg, h)| (cfg.label.clone().unwrap_or_else(|| format!("measured ({})", cfg.column)), h));
        plot::roll(&out.join("roll_all.png"), &format!("{}: sweep of {param}", case.name), &runs, refs).context("drawing roll_all.png")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_outside_brackets_and_strings() {
        let v = split_values(r#"0.5, 1e-3,{"a": 1, "b": [2, 3]},"x,y",implicit"#).unwrap();
        assert_eq!(v, vec!["0.5", "1e-3", r#"{"a": 1, "b": [2, 3]}"#, r#""x,y""#, "implicit"]);
    }

    #[test]
    fn malformed_value_lists_are_errors() {
        assert!(split_values("1,,2").unwrap_err().to_string().contains("value 2 is empty"));
        assert!(split_values(r#"{"a": 1"#).is_err());
        assert!(split_values("1]").is_err());
        assert!(split_values(r#""open"#).is_err());
    }

    #[test]
    fn objects_name_their_folders_by_the_members_that_differ() {
        let v = [r#"{"I0": 26.9, "K_df": 0.6, "B_phi": 0.326}"#.to_string(), r#"{"I0": 26.9, "K_df": 0.68, "B_phi": 0.2}"#.to_string()];
        assert_eq!(folder_names(&v), ["01_B_phi_0.326_K_df_0.6", "02_B_phi_0.2_K_df_0.68"]);
        assert_eq!(folder_names(&["0.5".to_string(), "1".to_string()]), ["01_0.5", "02_1"]);
    }

    #[test]
    fn slugs_are_path_safe() {
        assert_eq!(slug(r#"{"particles_across_depth": 16}"#), "particles_across_depth___16");
        assert_eq!(slug("0.54"), "0.54");
        assert_eq!(slug("///"), "value");
    }
}
