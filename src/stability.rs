//! `slosh stability`: sweeps one parameter of a case and judges the coupling's
//! stability at each point ([`slosh_coupler::stability`] defines the measure).

use std::path::Path;

use anyhow::{bail, Context, Result};
use plotters::prelude::*;
use slosh_coupler::stability::{assess, Assessment};
use slosh_coupler::{AcceleratorConfig, Predictor};

use crate::build;
use crate::case::{Case, FluidConfig, SchemeName, StructureConfig};

/// The parameters a sweep can vary.
pub const PARAMS: &str = "inertia_scale, ratio, dt, omega, scheme, predictor, accelerator, structure.<parameter>";

/// One point of a sweep.
pub struct Point {
    /// The value as given.
    pub value: String,
    /// Its number (the index for named values).
    pub x: f64,
    /// The verdict.
    pub assessment: Assessment,
}

fn number(v: &str) -> Result<f64> {
    v.trim().parse::<f64>().with_context(|| format!("`{v}` is not a number"))
}

fn structure_inertia(case: &mut Case) -> Result<&mut f64> {
    match &mut case.structure {
        StructureConfig::SphericRoll { params, .. } => Ok(&mut params.i0),
        StructureConfig::LinearRoll { params, .. } => Ok(&mut params.inertia),
        StructureConfig::Prescribed { .. } => bail!("a prescribed roll motion has no inertia to sweep"),
        StructureConfig::Fmu(_) => bail!(
            "this sweep scales a built-in structure's inertia; for an FMU sweep its parameter instead (--param structure.<name>)"
        ),
    }
}

/// The case with parameter `param` set to `value`.
pub fn apply(base: &Case, param: &str, value: &str) -> Result<Case> {
    let mut c = base.clone();
    match param {
        "inertia_scale" => *structure_inertia(&mut c)? *= number(value)?,
        "ratio" => {
            let Some(FluidConfig::RigidLiquid { added_inertia, .. }) = &c.fluid else {
                bail!("--param ratio needs a rigid_liquid fluid (r = added_inertia / structure inertia)");
            };
            let r = number(value)?;
            if !(r > 0.0) {
                bail!("ratio {r} must be positive");
            }
            let ia = *added_inertia;
            *structure_inertia(&mut c)? = ia / r;
        }
        "dt" => c.coupling.dt = number(value)?,
        "omega" => {
            let w = number(value)?;
            c.coupling.implicit.accelerator = c.coupling.implicit.accelerator.with_omega(w);
        }
        "scheme" => {
            c.coupling.scheme = serde_json::from_value(serde_json::json!(value.trim()))
                .with_context(|| format!("`{value}` is not a scheme (explicit_serial, explicit_parallel, implicit)"))?;
        }
        "predictor" => {
            c.coupling.predictor = serde_json::from_value::<Predictor>(serde_json::json!(value.trim()))
                .with_context(|| format!("`{value}` is not a predictor (constant, linear, quadratic)"))?;
        }
        "accelerator" => {
            c.coupling.scheme = SchemeName::Implicit;
            let omega = c.coupling.implicit.accelerator.omega();
            c.coupling.implicit.accelerator = serde_json::from_value::<AcceleratorConfig>(serde_json::json!({ "method": value.trim() }))
                .with_context(|| format!("`{value}` is not an accelerator (constant_relaxation needs omega: use aitken, iqn_ils)"))
                .or_else(|e| {
                    if value.trim() == "constant_relaxation" {
                        Ok(AcceleratorConfig::ConstantRelaxation { omega })
                    } else {
                        Err(e)
                    }
                })?;
        }
        p if p.starts_with("structure.") => {
            let name = &p["structure.".len()..];
            let v = number(value)?;
            if let StructureConfig::Fmu(slot) = &mut c.structure {
                slot.parameters.insert(name.to_string(), slosh_fmu::ParamValue::Number(v));
                c.validate().with_context(|| format!("{param} = {value}"))?;
                return Ok(c);
            }
            let slot = match (&mut c.structure, name) {
                // The roll parameters: the one table of them.
                (StructureConfig::SphericRoll { params, .. }, n) if slosh_structure::RollParams::parameter(n).is_some() => {
                    (slosh_structure::RollParams::parameter(n).expect("just found").field)(params)
                }
                (StructureConfig::LinearRoll { params, .. }, "inertia") => &mut params.inertia,
                (StructureConfig::LinearRoll { params, .. }, "damping") => &mut params.damping,
                (StructureConfig::LinearRoll { params, .. }, "stiffness") => &mut params.stiffness,
                (StructureConfig::LinearRoll { params, .. }, "moment") => &mut params.moment,
                _ => bail!("the structure has no parameter `{name}`"),
            };
            *slot = v;
        }
        _ => bail!("unknown --param `{param}` (one of: {PARAMS})"),
    }
    c.validate().with_context(|| format!("{param} = {value}"))?;
    Ok(c)
}

/// Runs the sweep, writes `stability.csv` and `stability.png` into `out`.
pub fn sweep(base: &Case, param: &str, values: &[String], out: &Path, growth_tol: f64, windows: usize) -> Result<Vec<Point>> {
    // The study's folder is its alone while it runs.
    let _hold = crate::lock::hold(out)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let mut points = Vec::new();
    for (k, v) in values.iter().enumerate() {
        let case = apply(base, param, v)?;
        let mut sim = build::cosimulation(&case).with_context(|| format!("{param} = {v}"))?;
        let signals = [format!("{}.phi", build::STRUCTURE), format!("{}.phi_ddot", build::STRUCTURE)];
        let sig: Vec<&str> = signals.iter().map(String::as_str).collect();
        let work = format!("{}.work_fluid", build::STRUCTURE);
        let a = assess(&mut sim, case.end_time, &sig, Some(&work), windows, growth_tol).with_context(|| format!("{param} = {v}"))?;
        let x = v.trim().parse::<f64>().unwrap_or(k as f64);
        points.push(Point { value: v.trim().to_string(), x, assessment: a });
    }
    let path = out.join("stability.csv");
    let mut w = csv::Writer::from_path(&path).with_context(|| format!("cannot create `{}`", path.display()))?;
    w.write_record([
        "param",
        "value",
        "stable",
        "growth_rate_1_s",
        "growth_phi_1_s",
        "growth_phi_ddot_1_s",
        "mean_iterations",
        "max_iterations",
        "nonconverged_steps",
        "steps",
        "work_difference_j",
        "error",
    ])?;
    for p in &points {
        let a = &p.assessment;
        let g = |i: usize| a.signal_growth.get(i).map(|x| format!("{x}")).unwrap_or_default();
        w.write_record([
            param.to_string(),
            p.value.clone(),
            a.stable.to_string(),
            format!("{}", a.growth_rate),
            g(0),
            g(1),
            format!("{}", a.mean_iterations),
            a.max_iterations.to_string(),
            a.nonconverged_steps.to_string(),
            a.steps.to_string(),
            if a.work_difference.is_nan() { String::new() } else { format!("{}", a.work_difference) },
            a.error.clone().unwrap_or_default(),
        ])?;
    }
    w.flush()?;
    plot(&out.join("stability.png"), base, param, &points, growth_tol).context("drawing stability.png")?;
    Ok(points)
}

fn plot(path: &Path, case: &Case, param: &str, points: &[Point], tol: f64) -> Result<()> {
    crate::plot::register_font();
    let e = |e: &dyn std::fmt::Display| anyhow::anyhow!("{e}");
    // Growth rates as a signed log: sign(g) log10(1 + |g|), infinite ones at the top.
    let f = |g: f64| if g.is_finite() { g.signum() * (1.0 + g.abs()).log10() } else { f64::NAN };
    let finite: Vec<f64> = points.iter().map(|p| f(p.assessment.growth_rate)).filter(|v| v.is_finite()).collect();
    let top = finite.iter().copied().fold(f(tol), f64::max).max(1.0) + 0.5;
    let bottom = finite.iter().copied().fold(0.0, f64::min) - 0.5;
    let (x0, x1) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x), b.max(p.x)));
    let pad = ((x1 - x0) * 0.05).max(0.5 * (x1.abs() + 1e-3) * 1e-2);
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: stability against {param}", case.name), ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), bottom..top)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(param)
        .y_desc("sign(g) log10(1 + |g|), g = envelope growth [1/s]")
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_series(LineSeries::new([(x0 - pad, f(tol)), (x1 + pad, f(tol))], BLACK.mix(0.5)))
        .map_err(|x| e(&x))?
        .label(format!("tolerance {tol} 1/s"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    let green = RGBColor(44, 160, 44);
    let red = RGBColor(214, 39, 40);
    for (stable, color, label) in [(true, green, "stable"), (false, red, "unstable")] {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.assessment.stable == stable)
            .map(|p| (p.x, { let v = f(p.assessment.growth_rate); if v.is_finite() { v } else { top - 0.25 } }))
            .collect();
        chart
            .draw_series(pts.into_iter().map(|(x, y)| Circle::new((x, y), 6, color.filled())))
            .map_err(|x| e(&x))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
