//! Roll-history plots (PNG, drawn with plotters and a bundled DejaVu Sans font).

use std::path::Path;
use std::sync::Once;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

use crate::reference::RollHistory;

static FONT: Once = Once::new();

/// Registers the bundled font as `sans-serif` (once per process).
pub fn register_font() {
    FONT.call_once(|| {
        // The font is compiled in, so a machine without fonts draws labels too.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        );
    });
}

const COLORS: [RGBColor; 5] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14)];

/// The `k`-th line colour of the plots.
pub fn color(k: usize) -> RGBColor {
    COLORS[k % COLORS.len()]
}

/// A chart with f64 axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// Draws a labelled line of colour `c`, two pixels wide.
pub fn labelled_line<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, pts: Vec<(f64, f64)>, c: RGBColor, label: &str) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .draw_series(LineSeries::new(pts, c.stroke_width(2)))
        .map_err(|e| anyhow!("{e}"))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    Ok(())
}

/// Draws the legend in the upper left corner.
pub fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// The label of an axis tick on an axis that spans about `span`: the shortest decimal,
/// and a tick within rounding of zero as `0` (not `-0.0`).
pub fn tick_label(span: f64) -> impl Fn(&f64) -> String {
    move |v: &f64| if v.abs() <= 1e-9 * span.abs() { "0".to_string() } else { crate::num::sig(*v, 6) }
}

/// A legend entry for a run of `case`: the liquid and its model, and the roll model.
pub fn run_label(case: &crate::case::Case) -> String {
    use crate::case::{FluidConfig, LiquidConfig, ResolutionConfig, StructureConfig};
    let liquid = |l: &LiquidConfig| match l {
        LiquidConfig::Preset(n) => n.clone(),
        LiquidConfig::Custom { density, .. } => format!("liquid of {} kg/m3", crate::num::fmt(*density)),
    };
    let fluid = match &case.fluid {
        None => "empty tank".to_string(),
        Some(FluidConfig::Sph { liquid: l, resolution, dimension, depth_friction, .. }) => {
            let res = match resolution {
                ResolutionConfig::Dx(d) => format!("dx {} m", crate::num::fmt(*d)),
                ResolutionConfig::ParticlesAcrossDepth(n) => format!("{} particles across the depth", crate::num::fmt(*n)),
            };
            let friction = if *dimension == 2 && depth_friction.enabled { " with front/back wall friction" } else { "" };
            format!("{}, {dimension}D SPH{friction} ({res})", liquid(l))
        }
        Some(FluidConfig::LinearSloshing { liquid: l, modes, .. }) => format!("{}, linear sloshing ({modes} modes)", liquid(l)),
        Some(FluidConfig::ShallowWater { liquid: l, cells, .. }) => format!("{}, shallow water ({cells} cells)", liquid(l)),
        Some(FluidConfig::RigidLiquid { .. }) => "rigid liquid".to_string(),
        Some(FluidConfig::Table { .. }) => "moment from a table".to_string(),
        Some(FluidConfig::Fmu(_)) => "liquid FMU".to_string(),
    };
    let structure = match &case.structure {
        StructureConfig::SphericRoll { .. } => "",
        StructureConfig::LinearRoll { .. } => ", linear roll",
        StructureConfig::Prescribed { .. } => ", prescribed roll",
        StructureConfig::Fmu(_) => ", roll FMU",
    };
    format!("simulated: {fluid}{structure}")
}

/// Draws roll angle [deg] against time for several runs and an optional measured record
/// (dashed, on top of the runs, so that it stays visible where they agree).
pub fn roll(path: &Path, title: &str, runs: &[(&str, &[f64], &[f64])], reference: Option<(String, &RollHistory)>) -> Result<()> {
    register_font();
    let t_max = runs.iter().filter_map(|r| r.1.last().copied()).fold(0.0f64, f64::max).max(1e-3);
    let mut y_max = runs.iter().flat_map(|r| r.2.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    if let Some((_, r)) = &reference {
        y_max = y_max.max(r.max_abs(t_max));
    }
    let y_max = (y_max * 1.1).max(0.1);
    let root = BitMapBackend::new(path, (1200, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max, -y_max..y_max)
        .map_err(|e| anyhow!("{e}"))?;
    let (x_tick, y_tick) = (tick_label(t_max), tick_label(y_max));
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("roll angle phi [deg]")
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    for (k, (name, t, phi)) in runs.iter().enumerate() {
        let c = COLORS[k % COLORS.len()];
        let step = (t.len() / 20000).max(1);
        let pts: Vec<(f64, f64)> = t.iter().zip(phi.iter()).step_by(step).map(|(a, b)| (*a, *b)).collect();
        labelled_line(&mut chart, pts, c, name)?;
    }
    if let Some((label, r)) = reference {
        let pts: Vec<(f64, f64)> = r.t.iter().zip(&r.phi_deg).filter(|(t, _)| **t <= t_max).map(|(t, p)| (*t, *p)).collect();
        chart
            .draw_series(DashedLineSeries::new(pts, 6, 4, BLACK.stroke_width(1)))
            .map_err(|e| anyhow!("{e}"))?
            .label(label)
            // Dashed in the legend too, as the curve is.
            .legend(|(x, y)| plotters::element::DashedPathElement::new(vec![(x, y), (x + 20, y)], 6, 4, BLACK.stroke_width(1)));
    }
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::run_label;
    use crate::case::Case;

    /// Legend entries say the liquid and its model, not just the case name.
    #[test]
    fn legend_entries_name_the_liquid_and_the_model() {
        let label = |f: &str| run_label(&Case::load_with(std::path::Path::new(f), &[]).unwrap());
        assert_eq!(label("cases/spheric9_water_linear.json"), "simulated: water, linear sloshing (32 modes)");
        assert_eq!(label("cases/spheric9_water.json"), "simulated: water, 2D SPH with front/back wall friction (12 particles across the depth)");
        // The dimension is the case's as run, a preset's or an override's included.
        let c = Case::load_with(std::path::Path::new("cases/spheric9_water.json"), &["fluid.dimension=3".into(), "fluid.depth_friction.enabled=false".into()]).unwrap();
        assert_eq!(run_label(&c), "simulated: water, 3D SPH (12 particles across the depth)");
        assert_eq!(label("cases/spheric9_empty.json"), "simulated: empty tank");
    }

    /// A tick at zero reads `0`, never `-0.0`, whatever rounding put it a hair below.
    #[test]
    fn a_zero_tick_has_no_sign() {
        let f = super::tick_label(2.0);
        assert_eq!(f(&-1.3e-17), "0");
        assert_eq!(f(&-0.0), "0");
        assert_eq!(f(&-0.5), "-0.5");
        assert_eq!(f(&0.30000000000000004), "0.3");
    }
}
