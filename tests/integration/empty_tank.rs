//! The empty tank driven by the measured mass motion, end to end: `slosh run` against
//! an independent integration of the SPEC's equation and against the measured roll.

use crate::common::*;

use slosh_reference::empty_tank::{independent_empty_tank, EmptyTank};

#[test]
fn empty_tank_matches_an_independent_integration_and_the_measured_roll() {
    let dir = tempfile::tempdir().unwrap();
    let out = slosh(&["run", "cases/spheric9_empty.json", "--quiet", "--out", dir.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = json(&dir.path().join("summary.json"));
    let max30 = summary["max_abs_phi_deg"]["0-30"].as_f64().unwrap();
    let rms = summary["reference"]["rms_error_deg_0_30"].as_f64().unwrap();
    assert!(rms < 0.5, "RMS difference from the measured empty-tank roll over 0-30 s: {rms} deg");
    // The measured maximum over 0-30 s (SPEC: 35.89 deg) is read from the record itself.
    assert!((summary["reference"]["max_abs_phi_deg"]["0-30"].as_f64().unwrap() - 35.89).abs() < 0.01);

    let reference = independent_empty_tank(30.0, 0.540);
    let ref_max = reference.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
    assert!((max30 - ref_max).abs() < EmptyTank::TOLERANCE_DEG, "max |phi| 0-30 s: slosh {max30} deg, independent {ref_max} deg");

    // Point by point against the independent integration.
    let c = columns(&dir.path().join("timeseries.csv"), &["t_s", "phi_rad"]);
    let mut sq = 0.0;
    for (t, p) in &reference {
        let k = (t / 1e-3).round() as usize;
        assert!((c[0][k] - t).abs() < 1e-9);
        sq += (c[1][k].to_degrees() - p).powi(2);
    }
    let rms_ind = (sq / reference.len() as f64).sqrt();
    assert!(rms_ind < EmptyTank::TOLERANCE_DEG, "RMS difference from the independent integration: {rms_ind} deg");
    eprintln!("empty tank: max|phi| 0-30 s = {max30:.3} deg (independent {ref_max:.3}), RMS vs measured {rms:.3} deg, vs independent {rms_ind:.2e} deg");
}

#[test]
fn outputs_have_the_documented_columns_and_summary_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = slosh(&["run", "cases/sinusoid_mass.json", "--quiet", "--out", dir.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
    let header = text.lines().next().unwrap();
    for col in ["t_s", "xi_m", "phi_rad", "phi_dot_rad_s", "phi_ddot_rad_s2", "q_fluid_nm"] {
        assert!(header.split(',').any(|h| h == col), "missing column {col}: {header}");
    }
    let s = json(&dir.path().join("summary.json"));
    assert_eq!(s["case"], "sinusoid_mass");
    for w in ["0-20", "0-30", "all"] {
        assert!(s["max_abs_phi_deg"][w].as_f64().unwrap() > 1.0, "window {w}");
    }
    assert!(s["wall_time_s"].as_f64().unwrap() > 0.0);
    assert!(dir.path().join("roll.png").metadata().unwrap().len() > 1000);
    // The mass law is the sinusoid itself: xi(t) = -0.1 sin(2 pi t / 1.957) after the ramp.
    let c = columns(&dir.path().join("timeseries.csv"), &["t_s", "xi_m"]);
    for (t, x) in c[0].iter().zip(&c[1]).filter(|(t, _)| **t > 2.0) {
        assert!((x + 0.1 * (2.0 * std::f64::consts::PI * t / 1.957).sin()).abs() < 1e-12);
    }
}

/// The independent integration's rig is the SPEC's as the program reads it
/// (`cases/data/spheric9.json`), and its mass motion the record's: the comparisons above
/// give both the same equation and the same drive.
#[test]
fn the_independent_integration_has_the_programs_rig_and_drive() {
    let (r, d) = (EmptyTank::spheric9(), slosh_spheric9::data());
    assert_eq!((r.i0, r.m, r.s_g, r.b_phi, r.k_df, r.g), (d.rig.i0, d.rig.m, d.rig.s_g, d.rig.b_phi, d.rig.k_df, d.gravity));
    let motion = slosh_reference::empty_tank::MassMotion::spheric9();
    let c = columns(&root().join("cases/data/spheric9_T1-94_A100mm.csv"), &["t_s", "xi_m", "dxi_dt_m_s"]);
    assert!(motion.t == c[0] && motion.xi == c[1] && motion.xi_dot == c[2], "the record read two ways");
}
