//! The merged study as text (`validation.md`) and as a plot (`validation.png`).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{anyhow, Result};

use super::merge::{Report, Row};

fn c2(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "-".into())
}

/// The report as Markdown.
pub fn markdown(r: &Report) -> String {
    let mut s = String::from("# Validation, SPHERIC Test 9 (ASME V&V 20)\n\n");
    match r.plan.drive.as_str() {
        "estimated" => {
            s += "Drive: each liquid's mass motion is the recorded one played at the liquid run's estimated mean period (`slosh drive spheric9`, from the measured roll of 0-16 s; the uncertainty is an input of every model):\n\n| liquid | period [s] | u [s] |\n|---|---|---|\n";
            for d in &r.plan.drives {
                s += &format!("| {} | {:.4} | {:.4} |\n", d.liquid, crate::drive::rounded(d.period_s), d.u_s);
            }
            s += &format!("\nThe recorded mass motion's own mean period: {:.4} s (the empty run's drive).\n\n", r.plan.drives.first().map_or(f64::NAN, |d| d.record_period_s));
        }
        _ => s += "Drive: the mass motion as recorded (the empty run's) for every liquid.\n\n",
    }
    s += "Standard uncertainties; `E = S - D`; `u_val = sqrt(u_num^2 + u_input^2 + u_D^2)`; within when |E| <= u_val, else a model-form error of at least |E| - u_val. Method: docs/validation.md.\n\n";
    s += "## Verdict\n\n| liquid | model | quantity | S | D | E | u_num | u_input | u_D | u_val | verdict | convergence | calibrated S |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for row in &r.rows {
        let conv = row.numerical.as_ref().map(|n| format!("{:?}", n.convergence).to_lowercase()).unwrap_or_else(|| "-".into());
        match &row.comparison {
            Some(c) => {
                let mut verdict = if c.within { "within".to_string() } else { format!("model error >= {:.2}", c.model_error_at_least) };
                if !row.note.is_empty() {
                    verdict += &format!(" ({})", row.note);
                }
                // Lags in s to the ms, the rest to 0.01.
                let p = if row.quantity.starts_with("lag") { 3 } else { 2 };
                s += &format!(
                    "| {} | {} | {} | {:.p$} | {:.p$} | {:+.p$} | {:.p$} | {:.p$} | {:.3} | {:.p$} | {} | {} | {} |\n",
                    row.liquid, row.model, row.quantity, c.s, c.d, c.e, c.u_num, c.u_input, c.u_d, c.u_val, verdict, conv, c2(row.calibrated)
                );
            }
            None if row.s.is_none() => {}
            None => {
                let un = row.numerical.as_ref().map(|n| n.standard);
                let ui = row.input_components.values().map(|v| v * v).sum::<f64>().sqrt();
                let note = if row.s.is_some() { "target < 1 deg".to_string() } else { row.note.clone() };
                s += &format!("| {} | {} | {} | {} | - | - | {} | {:.2} | - | - | {} | {} | {} |\n", row.liquid, row.model, row.quantity, c2(row.s), c2(un), ui, note, conv, c2(row.calibrated));
            }
        }
    }
    let missing: Vec<String> = r.rows.iter().filter(|x| x.s.is_none()).map(|x| format!("{} {} {}", x.liquid, x.model, x.quantity)).collect();
    if !missing.is_empty() {
        s += &format!("\nNo figures (not run, no stored result): {}.\n", missing.join(", "));
    }
    s += "\nMaxima and RMS in deg, indicators in % (against each model's own empty tank for S, the measured empty tank for D), lags in s (the mean delay of the run's up-crossings behind the measured ones in the window; D = 0; oil's and glycerin's records end at 16 s, so they have the 0-10 s lag only).\n\n";
    s += "## Numerical uncertainty\n\n| liquid | model | quantity | levels (spacing: value), finest first | convergence | observed order | Fs | extrapolated | U (95 %) | method |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for row in &r.rows {
        if let Some(n) = &row.numerical {
            let lv: Vec<String> = n.levels.iter().map(|l| format!("{:.4}: {:.3}", l.h, l.value)).collect();
            s += &format!(
                "| {} | {} | {} | {} | {:?} | {} | {} | {} | {:.3} | {} |\n",
                row.liquid, row.model, row.quantity, lv.join("; "), n.convergence, c2(n.observed_order), c2(n.safety_factor), c2(n.extrapolated), n.expanded, n.method
            );
        }
    }
    s += "\n## Input and experimental components (standard uncertainties)\n\n| liquid | model | quantity | source | inputs | experimental |\n|---|---|---|---|---|---|\n";
    for row in r.rows.iter().filter(|x| x.quantity.starts_with("max") || x.quantity == "rms_0_30" || x.quantity.starts_with("lag")) {
        let f = |m: &BTreeMap<String, f64>| m.iter().map(|(k, v)| format!("{k}: {v:.3}")).collect::<Vec<_>>().join("; ");
        s += &format!("| {} | {} | {} | {} | {} | {} |\n", row.liquid, row.model, row.quantity, row.input_source, f(&row.input_components), f(&row.experimental_components));
    }
    let rig = &r.plan.rig;
    s += &format!("\n## The rig from `slosh identify` on the empty record (0-30 s)\n\nRMS {:.3} deg with the document's rig, {:.3} fitted.\n\n| group | start | fitted factor | u (10 %-RMS range, factor) |\n|---|---|---|---|\n", rig.rms_start_deg, rig.rms_fitted_deg);
    for (k, g) in rig.groups.iter().enumerate() {
        s += &format!("| {g} | {:?} | {:.4} | {:.4} |\n", rig.start[k], rig.fitted_factor[k], rig.factor_u[k]);
    }
    s += &format!("\nCorrelation: {}\n", rig.correlation.iter().map(|row| format!("[{}]", row.iter().map(|v| format!("{v:+.3}")).collect::<Vec<_>>().join(", "))).collect::<Vec<_>>().join(" "));
    if let Some(c) = &r.plan.calibration {
        s += &format!(
            "\n## Calibrated on water, predicting oil and glycerin\n\nShallow-water model fitted to the measured water roll over {:.0}-{:.0} s ({} runs): fill {:.2} mm (range +-{} mm), friction factor on K_df and B_phi {:.3} (range +-{}), correlation {}; RMS {:.3} -> {:.3} deg. Oil and glycerin: the same fill, the friction's excess scaled by the liquid's weight (factor 1 + (f - 1) rho/998).\n\n| liquid | model | max 0-20 calibrated | D | max 0-30 calibrated | D |\n|---|---|---|---|---|---|\n",
            c.window.0, c.window.1, c.evaluations, c.fill_m * 1e3, c.fill_range_m.map(|v| format!("{:.2}", v * 1e3)).unwrap_or("-".into()), c.friction_factor,
            c.friction_range.map(|v| format!("{v:.3}")).unwrap_or("-".into()), c.correlation.map(|v| format!("{v:+.3}")).unwrap_or("-".into()), c.rms_start_deg, c.rms_fitted_deg
        );
        for liquid in &r.plan.liquids {
            for model in &r.plan.models {
                let f = |q: &str| r.rows.iter().find(|x| &x.liquid == liquid && &x.model == model && x.quantity == q).and_then(|x| x.calibrated);
                if f("max_0_30").is_some() {
                    let m = r.measured[liquid.as_str()];
                    s += &format!("| {liquid} | {model} | {} | {:.2} | {} | {:.2} |\n", c2(f("max_0_20")), m[0], c2(f("max_0_30")), m[1]);
                }
            }
        }
    }
    if !r.energy.is_empty() {
        s += "\n## Energy the liquid takes per drive cycle (each run's own drive period), 4 s windows [J]\n\n| source |";
        let w = &r.energy[0].windows;
        for (a, b) in w {
            s += &format!(" {a:.0}-{b:.0} s |");
        }
        s += "\n|---|";
        s += &"---|".repeat(w.len());
        s += "\n";
        for e in &r.energy {
            s += &format!("| {} | {} |\n", e.source, e.per_cycle_j.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(" | "));
        }
    }
    s += "\n## Samples\n\n| id | status | max 0-20 | max 0-30 | RMS 0-30 | lag 0-10 | lag 10-20 | lag 20-30 | wall [s] |\n|---|---|---|---|---|---|---|---|---|\n";
    let c3 = |v: Option<f64>| v.map(|x| format!("{x:+.3}")).unwrap_or_else(|| "-".into());
    for o in &r.outcomes {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            o.id, o.status, c2(o.max_deg[0]), c2(o.max_deg[1]), c2(o.rms_deg[1]), c3(o.lag_s[0]), c3(o.lag_s[1]), c3(o.lag_s[2]), o.wall_s.map(|w| format!("{w:.1}")).unwrap_or("-".into())
        );
    }
    s
}

/// The measured maximum over 0-30 s per liquid with its u_D, and each model's S with +-u_val.
pub(super) fn plot(path: &Path, r: &Report) -> Result<()> {
    use plotters::prelude::*;
    crate::plot::register_font();
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let rows: Vec<&Row> = r.rows.iter().filter(|x| x.quantity == "max_0_30" && x.comparison.is_some()).collect();
    let hi = rows.iter().map(|x| x.comparison.as_ref().map_or(0.0, |c| c.s.max(c.d) + c.u_val)).fold(10.0f64, f64::max) * 1.1;
    let nl = r.plan.liquids.len() as f64;
    let nm = r.plan.models.len() as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption("SPHERIC Test 9: max |phi| over 0-30 s, measured and each model +- u_val", ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.5..(nl - 0.5), 0.0..hi)
        .map_err(|e| anyhow!("{e}"))?;
    let liquids = r.plan.liquids.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(liquids.len())
        .x_label_formatter(&|x| liquids.get(x.round() as usize).filter(|_| (x - x.round()).abs() < 0.01).cloned().unwrap_or_default())
        .y_desc("max |phi|, 0-30 s [deg]")
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let width = 0.8 / (nm + 1.0);
    for (li, liquid) in r.plan.liquids.iter().enumerate() {
        let x0 = li as f64 - 0.4 + 0.5 * width;
        let d = r.measured[liquid.as_str()][1];
        let first = li == 0;
        let s = chart.draw_series([Circle::new((x0, d), 6, BLACK.filled())]).map_err(|e| anyhow!("{e}"))?;
        if first {
            s.label("measured").legend(|(x, y)| Circle::new((x, y), 5, BLACK.filled()));
        }
        for (mi, model) in r.plan.models.iter().enumerate() {
            let Some(c) = rows.iter().find(|x| &x.liquid == liquid && &x.model == model).and_then(|x| x.comparison.as_ref()) else { continue };
            let x = x0 + (mi + 1) as f64 * width;
            let col = crate::plot::color(mi);
            chart.draw_series([PathElement::new(vec![(x, c.s - c.u_val), (x, c.s + c.u_val)], col.stroke_width(3))]).map_err(|e| anyhow!("{e}"))?;
            let s = chart.draw_series([Circle::new((x, c.s), 5, col.filled())]).map_err(|e| anyhow!("{e}"))?;
            if first {
                s.label(model.clone()).legend(move |(x, y)| Circle::new((x, y), 5, col.filled()));
            }
        }
        chart.draw_series([PathElement::new(vec![(li as f64 - 0.45, d), (li as f64 + 0.45, d)], BLACK.mix(0.3).stroke_width(1))]).map_err(|e| anyhow!("{e}"))?;
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.9)).position(SeriesLabelPosition::UpperLeft).draw().map_err(|e| anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}
