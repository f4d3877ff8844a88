//! Verification and validation arithmetic: the observed order of convergence and
//! Roache's grid convergence index (GCI) from three or two resolutions, and the ASME
//! V&V 20 combination of the numerical, input and experimental uncertainties into a
//! validation uncertainty against the comparison error `E = S - D`.
//!
//! Sources: Roache, *Verification and Validation in Computational Science and
//! Engineering* (1998) and J. Fluids Eng. 116 (1994) for the GCI; Celik, Ghia, Roache,
//! Freitas, Coleman, Raad, "Procedure for estimation and reporting of uncertainty due to
//! discretization in CFD applications", J. Fluids Eng. 130 (2008) 078001, for the
//! observed order with non-constant refinement ratios;
//! Oberkampf & Roy, *Verification and Validation in Scientific Computing* (2010),
//! section 8.6, for the factor-of-safety rule; Stern, Wilson, Coleman, Paterson,
//! J. Fluids Eng. 123 (2001) for the oscillatory case; ASME V&V 20-2009 for
//! `u_val = sqrt(u_num^2 + u_input^2 + u_D^2)`.

use serde::{Deserialize, Serialize};

/// One resolution of a convergence study: a representative spacing (any unit; only
/// ratios matter) and the quantity's value there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Level {
    /// Representative spacing `h` (smaller is finer).
    pub h: f64,
    /// The quantity.
    pub value: f64,
}

/// How a three-level series converges (Celik et al. 2008, with `e21 = f2 - f1`,
/// `e32 = f3 - f2`, 1 the finest).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Convergence {
    /// The differences shrink with refinement and keep their sign.
    Monotone,
    /// The differences change sign: no Richardson extrapolation.
    Oscillatory,
    /// The differences keep their sign but grow with refinement (observed order <= 0).
    Divergent,
    /// Two or more levels give the same value: converged to the figures shown.
    Converged,
    /// Two levels only: no observed order.
    TwoLevels,
}

/// Observed order of three levels, `f1` the finest (Celik et al. 2008, eqs. (3)-(5),
/// with `s = sign(e32/e21)`). When the differences keep their sign (`s = 1`, the only
/// case with a power-law meaning) the order solves
/// `e32/e21 = r21^p (r32^p - 1)/(r21^p - 1)`, whose right side grows with `p` from
/// `ln r32 / ln r21` (at `p -> 0`) without bound: it is found by bisection, which always
/// converges. Celik's fixed-point iteration `p = |ln|e32/e21| + q(p)| / ln r21`,
/// `q(p) = ln((r21^p - s)/(r32^p - s))`, has the same root but diverges when `r32` is
/// much larger than `r21` (its slope tends to `1 - ln r32 / ln r21`, beyond -1 for
/// ratios 4/3 and 3, i.e. 48, 36 and 12 across); it is kept for `s = -1`. None when the
/// differences vanish, have no positive order or the iteration does not converge.
pub fn observed_order(f1: f64, f2: f64, f3: f64, r21: f64, r32: f64) -> Option<f64> {
    let (e21, e32) = (f2 - f1, f3 - f2);
    if e21 == 0.0 || e32 == 0.0 || !(r21 > 1.0 && r32 > 1.0) {
        return None;
    }
    let s = (e32 / e21).signum();
    if s > 0.0 {
        let (l21, l32) = (r21.ln(), r32.ln());
        let target = (e32 / e21).ln();
        // ln of the right side, written with expm1 so it stays exact near p = 0.
        let ln_rhs = |p: f64| (p * l32).exp_m1().ln() - (-(-p * l21).exp_m1()).ln();
        if !(target > (l32 / l21).ln()) {
            return None;
        }
        let mut hi = 1.0;
        while ln_rhs(hi) < target {
            hi *= 2.0;
            if hi * l32 > 600.0 {
                return None;
            }
        }
        let mut lo = 0.0;
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if ln_rhs(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-14 * hi {
                break;
            }
        }
        return Some(0.5 * (lo + hi));
    }
    let mut p = ((e32 / e21).abs().ln() / r21.ln()).abs();
    for _ in 0..500 {
        let q = ((r21.powf(p) - s) / (r32.powf(p) - s)).ln();
        let next = ((e32 / e21).abs().ln() + q).abs() / r21.ln();
        if !next.is_finite() {
            return None;
        }
        if (next - p).abs() < 1e-12 {
            return Some(next);
        }
        p = next;
    }
    None
}

/// Richardson's extrapolated value from the finest pair: `(r^p f1 - f2) / (r^p - 1)`.
pub fn extrapolated(f1: f64, f2: f64, r21: f64, p: f64) -> f64 {
    let rp = r21.powf(p);
    (rp * f1 - f2) / (rp - 1.0)
}

/// Roache's GCI of the fine solution of a pair, relative: `Fs |e_a| / (r^p - 1)` with
/// `e_a = |(f1 - f2)/f1|` (Celik et al. 2008, eq. (7)).
#[cfg_attr(not(test), allow(dead_code))] // the relative form of Celik's table; the study uses the absolute one
pub fn gci_fine_relative(f1: f64, f2: f64, r21: f64, p: f64, fs: f64) -> f64 {
    fs * ((f1 - f2) / f1).abs() / (r21.powf(p) - 1.0)
}

/// The numerical-uncertainty estimate of one quantity from its resolution series.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NumericalUncertainty {
    /// The levels, finest first.
    pub levels: Vec<Level>,
    /// How they converge.
    pub convergence: Convergence,
    /// The observed order (three monotone levels).
    pub observed_order: Option<f64>,
    /// The order used in the GCI.
    pub order_used: Option<f64>,
    /// The factor of safety used.
    pub safety_factor: Option<f64>,
    /// The extrapolated value.
    pub extrapolated: Option<f64>,
    /// The expanded uncertainty (about 95 %) of the nominal level's value, in the
    /// quantity's unit: `Fs |f_nominal - f_ext|` (a GCI) or, where no GCI exists, the
    /// bound stated in `method`.
    pub expanded: f64,
    /// The standard uncertainty `expanded / 1.15` (see `docs/validation.md`).
    pub standard: f64,
    /// How `expanded` was obtained.
    pub method: String,
}

/// The expansion factor taking the (about 95 %) GCI to a standard uncertainty.
pub const GCI_COVERAGE_FACTOR: f64 = 1.15;

/// The numerical uncertainty of the value at level `nominal` (an index into `levels`,
/// which must be sorted finest first and hold two or three levels), for a method of
/// formal order `p_formal`.
///
/// Three monotone levels: observed order; when it lies within 10 % of the formal order
/// the GCI takes it with `Fs = 1.25`, otherwise `Fs = 3` with the order clipped to
/// `[0.5, p_formal]` (Oberkampf & Roy 2010, 8.6.3; Roache's "revert to the formal order
/// and Fs = 3"). Two levels: `Fs = 3` and the formal order. Oscillatory: half the range
/// of the three values (Stern et al. 2001). Divergent: `3` times the largest
/// difference, a bound and not a GCI.
pub fn numerical_uncertainty(levels: &[Level], nominal: usize, p_formal: f64) -> Result<NumericalUncertainty, String> {
    if !(2..=3).contains(&levels.len()) {
        return Err(format!("a convergence study needs two or three levels, got {}", levels.len()));
    }
    if nominal >= levels.len() {
        return Err(format!("nominal level {nominal} is not among the {} levels", levels.len()));
    }
    if levels.iter().any(|l| !(l.h > 0.0 && l.h.is_finite() && l.value.is_finite())) {
        return Err("every level needs a positive finite spacing and a finite value".into());
    }
    if levels.windows(2).any(|w| !(w[1].h > w[0].h)) {
        return Err("levels must be sorted finest first with distinct spacings".into());
    }
    let fnom = levels[nominal].value;
    let done = |convergence, observed_order, order_used, safety_factor, extrapolated: Option<f64>, expanded: f64, method: String| NumericalUncertainty {
        levels: levels.to_vec(),
        convergence,
        observed_order,
        order_used,
        safety_factor,
        extrapolated,
        expanded,
        standard: expanded / GCI_COVERAGE_FACTOR,
        method,
    };
    let f1 = levels[0].value;
    let f2 = levels[1].value;
    let r21 = levels[1].h / levels[0].h;
    if levels.len() == 2 {
        if f1 == f2 {
            return Ok(done(Convergence::Converged, None, None, None, Some(f1), 0.0, "two levels agree exactly".into()));
        }
        let fext = extrapolated(f1, f2, r21, p_formal);
        let fs = 3.0;
        return Ok(done(
            Convergence::TwoLevels,
            None,
            Some(p_formal),
            Some(fs),
            Some(fext),
            fs * (fnom - fext).abs(),
            format!("GCI from two levels: Fs = 3 with the assumed order {p_formal}"),
        ));
    }
    let f3 = levels[2].value;
    let r32 = levels[2].h / levels[1].h;
    let (e21, e32) = (f2 - f1, f3 - f2);
    if e21 == 0.0 && e32 == 0.0 {
        return Ok(done(Convergence::Converged, None, None, None, Some(f1), 0.0, "three levels agree exactly".into()));
    }
    if e21 == 0.0 {
        // The finest pair agrees: converged at the fine end; the coarse difference is the bound.
        return Ok(done(Convergence::Converged, None, None, None, Some(f1), if nominal == 2 { 1.25 * e32.abs() } else { 0.0 }, "the two finest levels agree".into()));
    }
    let lo = f1.min(f2).min(f3);
    let hi = f1.max(f2).max(f3);
    if e32 * e21 < 0.0 {
        return Ok(done(
            Convergence::Oscillatory,
            None,
            None,
            None,
            None,
            0.5 * (hi - lo),
            "oscillatory convergence: no GCI; half the range of the three values (Stern et al. 2001)".into(),
        ));
    }
    // Same sign: the differences must shrink towards the fine end for a positive order.
    // For an order p > 0, |e32/e21| = r21^p (r32^p - 1)/(r21^p - 1), which tends to
    // ln r32 / ln r21 as p -> 0: a smaller ratio has no positive order (Celik's
    // absolute value would hide that).
    // `observed_order` returns None for exactly that case.
    let Some(p_obs) = observed_order(f1, f2, f3, r21, r32) else {
        return Ok(done(
            Convergence::Divergent,
            None,
            None,
            None,
            None,
            3.0 * (hi - lo),
            "the differences grow with refinement (no positive observed order): no GCI; bound 3 x the largest difference".into(),
        ));
    };
    let (p, fs) = if ((p_obs - p_formal) / p_formal).abs() <= 0.1 { (p_obs, 1.25) } else { (p_obs.clamp(0.5, p_formal), 3.0) };
    let fext = extrapolated(f1, f2, r21, p);
    Ok(done(
        Convergence::Monotone,
        Some(p_obs),
        Some(p),
        Some(fs),
        Some(fext),
        fs * (fnom - fext).abs(),
        if fs == 1.25 {
            format!("GCI, observed order {p_obs:.2} within 10 % of the formal {p_formal}: Fs = 1.25")
        } else {
            format!("GCI, observed order {p_obs:.2} not within 10 % of the formal {p_formal}: Fs = 3 with order {p:.2}")
        },
    ))
}

/// The numerical uncertainty of a `nominal` level coarser than every level of the
/// convergence study `fine` (two or three levels, finest first): the fine end sets the
/// convergence, the observed order, the factor of safety and the extrapolated value
/// (as [`numerical_uncertainty`] finds them for its coarsest level), and the nominal's
/// value is measured against them. Monotone or two levels: `Fs |f_nominal - f_ext|`,
/// Roache's GCI of a coarse grid with the fine study's extrapolation. Oscillatory: half
/// the range of the fine levels and the nominal; divergent: 3 times that range; levels
/// that agree: 1.25 times the nominal's distance from them. The levels reported are the
/// fine ones and then the nominal.
pub fn numerical_uncertainty_of_coarser(fine: &[Level], nominal: Level, p_formal: f64) -> Result<NumericalUncertainty, String> {
    let last = fine.last().ok_or("a convergence study needs two or three levels, got 0")?;
    if !(nominal.h > last.h && nominal.value.is_finite()) {
        return Err(format!("the nominal level (h = {}) must be coarser than the study's coarsest (h = {})", nominal.h, last.h));
    }
    let mut u = numerical_uncertainty(fine, fine.len() - 1, p_formal)?;
    let lo = fine.iter().map(|l| l.value).fold(nominal.value, f64::min);
    let hi = fine.iter().map(|l| l.value).fold(nominal.value, f64::max);
    let ratio = nominal.h / last.h;
    let (expanded, method) = match (u.convergence, u.safety_factor, u.extrapolated) {
        (Convergence::Monotone | Convergence::TwoLevels, Some(fs), Some(fext)) => {
            (fs * (nominal.value - fext).abs(), format!("{}; the nominal, {ratio:.3} times coarser than the study, against its extrapolation", u.method))
        }
        (Convergence::Oscillatory, ..) => (0.5 * (hi - lo), "oscillatory convergence at the fine end: no GCI; half the range of those levels and the nominal".into()),
        (Convergence::Divergent, ..) => (3.0 * (hi - lo), "the differences grow with refinement at the fine end: no GCI; bound 3 x the range of those levels and the nominal".into()),
        _ => (1.25 * (nominal.value - fine[0].value).abs(), "the fine levels agree; 1.25 x the nominal's distance from them".into()),
    };
    u.levels.push(nominal);
    u.expanded = expanded;
    u.standard = expanded / GCI_COVERAGE_FACTOR;
    u.method = method;
    Ok(u)
}

/// The V&V 20 comparison of one quantity.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Comparison {
    /// Simulation `S`.
    pub s: f64,
    /// Experiment `D`.
    pub d: f64,
    /// `E = S - D`.
    pub e: f64,
    /// Standard uncertainties.
    pub u_num: f64,
    /// Input.
    pub u_input: f64,
    /// Experimental.
    pub u_d: f64,
    /// `sqrt(u_num^2 + u_input^2 + u_D^2)`.
    pub u_val: f64,
    /// `|E| <= u_val`: the model-form error cannot be told from the uncertainties.
    pub within: bool,
    /// `max(|E| - u_val, 0)`: the least model-form error the comparison shows.
    pub model_error_at_least: f64,
}

/// V&V 20: `E = S - D`, `u_val = sqrt(u_num^2 + u_input^2 + u_D^2)`; within when
/// `|E| <= u_val`, else the model-form error is at least `|E| - u_val` (in the
/// one-standard-uncertainty sense of V&V 20, section 1-5).
pub fn compare(s: f64, d: f64, u_num: f64, u_input: f64, u_d: f64) -> Comparison {
    let e = s - d;
    let u_val = (u_num * u_num + u_input * u_input + u_d * u_d).sqrt();
    Comparison { s, d, e, u_num, u_input, u_d, u_val, within: e.abs() <= u_val, model_error_at_least: (e.abs() - u_val).max(0.0) }
}

/// `sqrt(d^T R d)`: the standard uncertainty of a quantity from the signed effects
/// `d_i = c_i u_i` of correlated inputs with correlation matrix `R` (GUM, eq. 16).
pub fn correlated_sum(effects: &[f64], correlation: &[Vec<f64>]) -> f64 {
    let n = effects.len();
    let mut v = 0.0;
    for i in 0..n {
        for j in 0..n {
            let r = if i == j { 1.0 } else { correlation.get(i).and_then(|row| row.get(j)).copied().unwrap_or(0.0) };
            v += effects[i] * r * effects[j];
        }
    }
    v.max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Celik et al. (2008), Table 1, the reattachment length phi = x_r/H (the first
    /// column): N = 18000, 8000, 4500 cells (r21 = 1.5, r32 = 1.333), phi = 6.063,
    /// 5.972, 5.863; the paper gives p = 1.53, phi_ext = 6.1685, e_a21 = 1.5 %,
    /// e_ext21 = 1.7 %, GCI_fine21 = 2.2 %.
    #[test]
    fn celik_2008_table_1_first_column() {
        let (f1, f2, f3) = (6.063, 5.972, 5.863);
        let p = observed_order(f1, f2, f3, 1.5, 1.333).unwrap();
        assert!((p - 1.53).abs() < 0.01, "p = {p}");
        let ext = extrapolated(f1, f2, 1.5, p);
        assert!((ext - 6.1685).abs() < 0.002, "ext = {ext}");
        let ea = ((f1 - f2) / f1).abs();
        assert!((ea * 100.0 - 1.5).abs() < 0.05, "e_a = {ea}");
        let eext = ((ext - f1) / ext).abs();
        assert!((eext * 100.0 - 1.7).abs() < 0.05, "e_ext = {eext}");
        let gci = gci_fine_relative(f1, f2, 1.5, p, 1.25);
        assert!((gci * 100.0 - 2.2).abs() < 0.05, "GCI = {gci}");
    }

    /// A manufactured series with a known answer: f(h) = 1 + 0.3 h^2 at h = 1, 2, 4
    /// (and at the non-uniform 1, 1.5, 2.5): order 2, limit 1.
    #[test]
    fn manufactured_second_order_series() {
        for hs in [[1.0, 2.0, 4.0], [1.0, 1.5, 2.5]] {
            let lv: Vec<Level> = hs.iter().map(|&h| Level { h, value: 1.0 + 0.3 * h * h }).collect();
            let u = numerical_uncertainty(&lv, 1, 2.0).unwrap();
            assert_eq!(u.convergence, Convergence::Monotone);
            assert!((u.observed_order.unwrap() - 2.0).abs() < 1e-9, "{u:?}");
            assert!((u.extrapolated.unwrap() - 1.0).abs() < 1e-12);
            assert_eq!(u.safety_factor, Some(1.25));
            // The nominal (middle) level's error is exactly 0.3 h2^2.
            assert!((u.expanded - 1.25 * 0.3 * hs[1] * hs[1]).abs() < 1e-9);
            // Fs = 3 and the formal order when the formal order is claimed to be 1.
            let u1 = numerical_uncertainty(&lv, 0, 1.0).unwrap();
            assert_eq!(u1.safety_factor, Some(3.0));
            assert_eq!(u1.order_used, Some(1.0));
        }
    }

    /// Ratios 4/3 and 3 (48, 36 and 12 across), where Celik's fixed-point iteration
    /// diverges: f(h) = 1 + 0.3 h^p for p = 0.5, 1, 2 at h = 3, 4 and 12 has order p.
    #[test]
    fn observed_order_with_very_unequal_ratios() {
        for p in [0.5, 1.0, 2.0] {
            let f = |h: f64| 1.0 + 0.3 * h.powf(p);
            let got = observed_order(f(3.0), f(4.0), f(12.0), 4.0 / 3.0, 3.0).unwrap();
            assert!((got - p).abs() < 1e-9, "{got} vs {p}");
        }
        // Differences that shrink too little for any positive order: none.
        assert!(observed_order(10.0, 10.1, 10.2, 4.0 / 3.0, 3.0).is_none());
    }

    /// A nominal coarser than the study: f(h) = 1 + 0.3 h at h = 1, 1.5, 2 and the
    /// nominal at h = 4: order 1 (the formal), limit 1, the nominal's error 1.2.
    #[test]
    fn a_coarser_nominal_takes_the_fine_study_extrapolation() {
        let lv = |h: f64| Level { h, value: 1.0 + 0.3 * h };
        let u = numerical_uncertainty_of_coarser(&[lv(1.0), lv(1.5), lv(2.0)], lv(4.0), 1.0).unwrap();
        assert_eq!(u.convergence, Convergence::Monotone);
        assert!((u.observed_order.unwrap() - 1.0).abs() < 1e-9 && u.safety_factor == Some(1.25), "{u:?}");
        assert!((u.extrapolated.unwrap() - 1.0).abs() < 1e-9);
        assert!((u.expanded - 1.25 * 1.2).abs() < 1e-9, "{u:?}");
        assert_eq!(u.levels.len(), 4);
        // Oscillatory at the fine end: half the range of all four values.
        let w = |h: f64, value: f64| Level { h, value };
        let o = numerical_uncertainty_of_coarser(&[w(1.0, 2.0), w(1.5, 2.1), w(2.0, 2.05)], w(4.0, 1.7), 1.0).unwrap();
        assert_eq!(o.convergence, Convergence::Oscillatory);
        assert!((o.expanded - 0.5 * 0.4).abs() < 1e-12);
        assert!(numerical_uncertainty_of_coarser(&[lv(1.0), lv(2.0)], lv(1.5), 1.0).is_err());
    }

    #[test]
    fn oscillatory_and_divergent_series_have_no_gci() {
        let lv = |v: [f64; 3]| vec![Level { h: 1.0, value: v[0] }, Level { h: 1.5, value: v[1] }, Level { h: 2.0, value: v[2] }];
        let o = numerical_uncertainty(&lv([2.49, 2.41, 2.51]), 2, 1.0).unwrap();
        assert_eq!(o.convergence, Convergence::Oscillatory);
        assert!((o.expanded - 0.05).abs() < 1e-12);
        // 12.47, 12.23, 12.18: the fine difference is the larger one.
        let d = numerical_uncertainty(&lv([12.47, 12.23, 12.18]), 2, 1.0).unwrap();
        assert_eq!(d.convergence, Convergence::Divergent);
        assert!((d.expanded - 3.0 * 0.29).abs() < 1e-9);
        let t = numerical_uncertainty(&[Level { h: 1.0, value: 11.77 }, Level { h: 2.0, value: 11.80 }], 1, 1.0).unwrap();
        assert_eq!(t.convergence, Convergence::TwoLevels);
        // f_ext = 11.77 - 0.03 = 11.74; nominal 11.80: 3 x 0.06.
        assert!((t.expanded - 0.18).abs() < 1e-9);
        assert!(numerical_uncertainty(&lv([1.0, 2.0, 3.0])[..1], 0, 1.0).is_err());
        assert!(numerical_uncertainty(&[Level { h: 2.0, value: 1.0 }, Level { h: 1.0, value: 1.0 }], 0, 1.0).is_err());
    }

    #[test]
    fn vv20_combination() {
        // 2, 3, 6 -> 7 (a Pythagorean quadruple).
        let c = compare(10.0, 3.0, 2.0, 3.0, 6.0);
        assert!((c.u_val - 7.0).abs() < 1e-12);
        assert!(c.within && c.model_error_at_least == 0.0);
        let c = compare(12.18, 9.25, 0.5, 0.5, 0.1);
        assert!(!c.within);
        assert!((c.model_error_at_least - (2.93 - (0.51f64).sqrt())).abs() < 1e-9);
        // Fully correlated effects add, anti-correlated cancel.
        assert!((correlated_sum(&[1.0, 1.0], &[vec![1.0, 1.0], vec![1.0, 1.0]]) - 2.0).abs() < 1e-12);
        assert!(correlated_sum(&[1.0, 1.0], &[vec![1.0, -1.0], vec![-1.0, 1.0]]).abs() < 1e-12);
        assert!((correlated_sum(&[3.0, 4.0], &[]) - 5.0).abs() < 1e-12);
    }
}
