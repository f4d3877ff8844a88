//! `moment.png`: the liquid's moment on the tank against time.

use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

/// Draws Q_fluid [N m] against t [s].
pub fn moment(path: &Path, title: &str, t: &[f64], q: &[f64]) -> Result<()> {
    crate::plot::register_font();
    let t_max = t.last().copied().unwrap_or(1.0).max(1e-3);
    let t_min = t.first().copied().unwrap_or(0.0).min(t_max - 1e-3);
    let y = q.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-6) * 1.1;
    let root = BitMapBackend::new(path, (1000, 450)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(t_min..t_max, -y..y)
        .map_err(|e| anyhow!("{e}"))?;
    let (x_tick, y_tick) = (crate::plot::tick_label(t_max - t_min), crate::plot::tick_label(y));
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("Q_fluid [N m]")
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series(LineSeries::new(t.iter().zip(q).filter(|(_, v)| v.is_finite()).map(|(a, b)| (*a, *b)), &RGBColor(31, 119, 180)))
        .map_err(|e| anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}
