//! Issue 12: resource limits, output folders that are never corrupted, interrupts,
//! `check` catching what `run` refuses, and the messages.

use std::time::{Duration, Instant};

use crate::common::*;

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), stderr(o));
}

fn run_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["run", "cases/spheric9_empty.json", "--quiet", "--out", out];
    v.extend_from_slice(extra);
    v
}

/// `end_time` 20 with `dt` 0.3 ended at 20.1 s: such a step is refused by `check` and
/// `run`, with steps that do divide suggested; a step that divides ends on the end time.
#[test]
fn a_step_that_does_not_divide_the_run_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let o = out.to_str().unwrap();
    for cmd in [vec!["check", "cases/spheric9_empty.json"], run_args(o, &[])] {
        let mut a = cmd.clone();
        a.extend(["--set", "end_time=20", "--set", "coupling.dt=0.3"]);
        let r = slosh(&a);
        assert_fails_with(&r, &["coupling.dt", "does not divide", "20.1", "0.2985"]);
        assert_eq!(r.status.code(), Some(1));
    }
    assert!(!out.exists(), "a refused run writes nothing");
    ok(&slosh(&run_args(o, &["--set", "end_time=2", "--set", "coupling.dt=0.25"])));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["end_time_s"].as_f64(), Some(2.0));
    let t = &columns(&out.join("timeseries.csv"), &["t_s"])[0];
    assert_eq!(t.len(), 9);
    assert_eq!(*t.last().unwrap(), 2.0);
}

/// A run that fails while it starts (building or initialising its components, here a
/// bad value in a column of the mass-motion table that only the model reads) still
/// writes summary.json `failed`.
#[test]
fn a_run_that_fails_at_initialisation_writes_a_summary() {
    let d = tempfile::tempdir().unwrap();
    let table = d.path().join("mass.csv");
    std::fs::write(&table, "t_s,xi_m,dxi_dt_m_s,d2xi_dt2_m_s2\n0,0,0,0\n1,abc,0,0\n2,0,0,0\n").unwrap();
    let out = d.path().join("r");
    let o = out.to_str().unwrap();
    let set = format!("structure.mass_motion.file={}", table.display());
    let r = slosh(&run_args(o, &["--set", &set, "--set", "end_time=2", "--set", "reference=null"]));
    assert_fails_with(&r, &["mass.csv", "before its first step"]);
    assert_eq!(r.status.code(), Some(1));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().unwrap().contains("mass.csv"), "{s}");
    assert_eq!(s["steps"], 0);
    // What it left (its summary alone) does not block the next run.
    ok(&slosh(&run_args(o, &["--set", "end_time=2"])));
    assert_eq!(json(&out.join("summary.json"))["status"], "completed");
}

/// `dt = 1e-9` aborted with a 252 GB allocation; `1e-300` ran forever: both are refused
/// before anything is written, and `--force` does not pass what the machine cannot hold.
#[test]
fn step_counts_that_cannot_fit_are_refused_before_the_run() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let o = out.to_str().unwrap();
    let r = slosh(&run_args(o, &["--set", "coupling.dt=1e-9"]));
    assert_fails_with(&r, &["3.15e10 coupling steps"]);
    assert_eq!(r.status.code(), Some(1));
    let r = slosh(&run_args(o, &["--set", "coupling.dt=1e-9", "--force"]));
    assert_fails_with(&r, &["memory", "more than this machine has", "refused"]);
    let r = slosh(&run_args(o, &["--set", "coupling.dt=1e-300"]));
    assert_fails_with(&r, &["coupling.dt", "1e-300", "more than can be counted"]);
    let r = slosh(&["check", "cases/spheric9_empty.json", "--set", "coupling.dt=1e-300"]);
    assert_fails_with(&r, &["more than can be counted"]);
    assert!(!out.exists(), "a refused run writes nothing");
}

/// `particles_across_depth = 1e9` built particles past 2.3 GB: `check` refuses it at
/// once from the counts alone; beyond a soft limit `--force` is the way past.
#[test]
fn check_prints_the_cost_and_refuses_what_cannot_fit() {
    let t = Instant::now();
    let r = slosh(&["check", "cases/spheric9_water.json", "--set", "fluid.resolution.particles_across_depth=1e9"]);
    assert_fails_with(&r, &["particles", "memory", "more than this machine has"]);
    assert!(t.elapsed() < Duration::from_secs(5), "took {:?}", t.elapsed());

    let r = slosh(&["check", "cases/spheric9_water.json"]);
    ok(&r);
    let text = String::from_utf8_lossy(&r.stdout);
    for w in ["ok", "coupling steps:", "particles:", "SPH steps:", "memory:", "output:", "wall time:"] {
        assert!(text.contains(w), "no {w:?} in {text}");
    }
    // Weeks of wall time: a soft limit.
    let fine = ["check", "cases/spheric9_water.json", "--set", "fluid.resolution.particles_across_depth=200"];
    assert_fails_with(&slosh(&fine), &["wall time", "--force"]);
    let mut forced = fine.to_vec();
    forced.push("--force");
    ok(&slosh(&forced));
}

/// The issue's sequence: a run to 12 s, a second run with another step into the same
/// folder, then resume: the rows were glued and time jumped back. Now the second run is
/// refused (naming what is there), `--overwrite` clears the folder, and resume finds no
/// stale checkpoint.
#[test]
fn a_folder_with_another_runs_files_is_refused_or_cleared() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("R");
    let o = out.to_str().unwrap();
    ok(&slosh(&run_args(o, &["--until", "12"])));
    assert!(out.join("checkpoint").is_dir());
    std::fs::create_dir_all(out.join("analysis")).unwrap();
    let r = slosh(&run_args(o, &["--set", "coupling.dt=0.0015"]));
    assert_fails_with(&r, &["already holds another run's files", "timeseries.csv", "summary.json", "checkpoint", "--overwrite"]);
    ok(&slosh(&run_args(o, &["--set", "coupling.dt=0.0015", "--set", "end_time=3", "--overwrite"])));
    assert!(!out.join("checkpoint").exists(), "the old checkpoint is cleared");
    assert!(out.join("analysis").is_dir(), "what is not a run's file stays");
    let r = slosh(&["run", "--resume", o, "--quiet"]);
    assert_fails_with(&r, &["holds no checkpoint"]);
    let t = &columns(&out.join("timeseries.csv"), &["t_s"])[0];
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(*t.last().unwrap(), 3.0);
}

/// Resume appends only to the files the checkpoint was taken beside.
#[test]
fn resume_verifies_the_files_beside_the_checkpoint() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    ok(&slosh(&run_args(a.to_str().unwrap(), &["--until", "1", "--set", "end_time=2"])));
    ok(&slosh(&run_args(b.to_str().unwrap(), &["--until", "1", "--set", "end_time=2", "--set", "coupling.dt=0.002"])));
    let sa = json(&a.join("summary.json"));
    let id = sa["run_id"].as_str().unwrap();
    assert_eq!(id.len(), 16);
    assert_ne!(Some(id), json(&b.join("summary.json"))["run_id"].as_str());
    // Another run's time series beside a's checkpoint.
    std::fs::copy(b.join("timeseries.csv"), a.join("timeseries.csv")).unwrap();
    let r = slosh(&["run", "--resume", a.to_str().unwrap(), "--quiet"]);
    assert_fails_with(&r, &["timeseries.csv", "cannot be resumed"]);
    // Another run's summary beside b's checkpoint.
    std::fs::copy(a.join("summary.json"), b.join("summary.json")).unwrap();
    let r = slosh(&["run", "--resume", b.to_str().unwrap(), "--quiet"]);
    assert_fails_with(&r, &["summary.json", "is from run"]);
}

fn sigterm(pid: u32) {
    let s = std::process::Command::new("kill").args(["-TERM", &pid.to_string()]).status().unwrap();
    assert!(s.success());
}

/// Starts `slosh ARGS`, waits until it is stepping (`ts` holds its first flushed rows),
/// stops it with SIGTERM and returns what it printed.
fn stopped_by_sigterm(args: &[&str], ts: &std::path::Path) -> std::process::Output {
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_slosh"))
        .args(args)
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while std::fs::metadata(ts).map(|m| m.len()).unwrap_or(0) < 2000 && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    sigterm(child.id());
    child.wait_with_output().unwrap()
}

/// SIGTERM (and Ctrl-C) stop a run with summary.json `interrupted` at the time reached
/// and a checkpoint; resume completes it to the same figures as an uninterrupted run.
#[test]
fn an_interrupted_run_writes_its_summary_and_resumes() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let whole = d.path().join("whole");
    // 400000 steps: a few seconds of wall time.
    let set = ["--set", "coupling.dt=2e-5", "--set", "end_time=8", "--set", "output.every=500"];
    let mut args = run_args(out.to_str().unwrap(), &set);
    args.retain(|a| *a != "--quiet");
    let ts = out.join("timeseries.csv");
    let r = stopped_by_sigterm(&args, &ts);
    assert_eq!(r.status.code(), Some(130), "{}", stderr(&r));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    let t_stop = s["end_time_s"].as_f64().unwrap();
    assert!(t_stop > 0.0 && t_stop < 8.0, "{t_stop}");
    assert_eq!(s["checkpoint"], true);
    assert!(out.join("checkpoint/master.json").is_file());
    assert!(stderr(&r).contains("--resume"), "{}", stderr(&r));
    let (cpu0, peak0) = (s["cpu_time_s"].as_f64().unwrap(), s["peak_memory_mb"].as_f64().unwrap());
    assert!(cpu0 > 0.0 && peak0 > 1.0, "{s}");

    ok(&slosh(&["run", "--resume", out.to_str().unwrap(), "--quiet"]));
    ok(&slosh(&run_args(whole.to_str().unwrap(), &set)));
    let (s1, s2) = (json(&out.join("summary.json")), json(&whole.join("summary.json")));
    assert_eq!(s1["status"], "completed");
    // The resumed run's CPU time and peak memory cover both segments: the CPU time goes
    // on from the first segment's, the peak is at least the first segment's.
    let (cpu1, peak1) = (s1["cpu_time_s"].as_f64().unwrap(), s1["peak_memory_mb"].as_f64().unwrap());
    assert!(cpu1 > cpu0 && peak1 >= peak0, "first segment {cpu0} s, {peak0} MB; whole {cpu1} s, {peak1} MB");
    assert_eq!(s1["max_abs_phi_deg"], s2["max_abs_phi_deg"]);
    assert_eq!(s1["reference"]["rms_error_deg"], s2["reference"]["rms_error_deg"]);
    assert_eq!(std::fs::read(&ts).unwrap(), std::fs::read(whole.join("timeseries.csv")).unwrap());
}

/// A benchmark stopped by SIGTERM stops its condition at the end of a step with an
/// `interrupted` summary and a checkpoint, says how to continue and exits non-zero;
/// `--resume` continues that condition to the figures of an uninterrupted run.
#[test]
fn an_interrupted_benchmark_keeps_its_condition_and_resumes() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("b");
    let set = ["--set", "coupling.dt=2e-5", "--set", "end_time=8", "--set", "output.every=500"];
    let mut args = vec!["benchmark", "spheric9", "--only", "empty", "--quiet", "--out", out.to_str().unwrap()];
    args.extend(set);
    let ts = out.join("empty/timeseries.csv");
    let r = stopped_by_sigterm(&args, &ts);
    assert!(!r.status.success(), "{}", stderr(&r));
    assert!(stderr(&r).contains("interrupted") && stderr(&r).contains("--resume"), "{}", stderr(&r));
    let s = json(&out.join("empty/summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert!(out.join("empty/checkpoint/master.json").is_file());
    let mut again = args.clone();
    again.push("--resume");
    ok(&slosh(&again));
    let whole = d.path().join("whole");
    ok(&slosh(&run_args(whole.to_str().unwrap(), &set)));
    let (s1, s2) = (json(&out.join("empty/summary.json")), json(&whole.join("summary.json")));
    assert_eq!(s1["status"], "completed");
    assert_eq!(s1["max_abs_phi_deg"], s2["max_abs_phi_deg"]);
    assert_eq!(std::fs::read(&ts).unwrap(), std::fs::read(whole.join("timeseries.csv")).unwrap());
}

/// Ctrl-C (SIGINT) does the same as SIGTERM.
#[test]
fn ctrl_c_stops_a_run_with_an_interrupted_summary() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let args = run_args(out.to_str().unwrap(), &["--set", "coupling.dt=2e-5", "--set", "end_time=8", "--set", "output.every=500"]);
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_slosh"))
        .args(&args)
        .current_dir(root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let ts = out.join("timeseries.csv");
    let t0 = Instant::now();
    while std::fs::metadata(&ts).map(|m| m.len()).unwrap_or(0) < 2000 && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let s = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(s.success());
    let r = child.wait_with_output().unwrap();
    assert_eq!(r.status.code(), Some(130), "{}", stderr(&r));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    let t = &columns(&ts, &["t_s"])[0];
    assert!(t.windows(2).all(|w| w[1] > w[0]) && *t.last().unwrap() <= s["end_time_s"].as_f64().unwrap());
}

/// A mass-motion table shorter than the run is refused (it was held at its last
/// value), by `check` and `run`; `"beyond_end": "hold"` says it is meant.
#[test]
fn a_table_shorter_than_the_run_is_refused_unless_held() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let o = out.to_str().unwrap();
    let long = ["--set", "end_time=40"];
    let mut c = vec!["check", "cases/spheric9_empty.json"];
    c.extend(long);
    assert_fails_with(&slosh(&c), &["structure.mass_motion.file", "31.524", "beyond_end"]);
    assert_fails_with(&slosh(&run_args(o, &long)), &["structure.mass_motion.file", "beyond_end"]);
    assert!(!out.exists());
    c.extend(["--set", "structure.mass_motion.beyond_end=hold"]);
    ok(&slosh(&c));
    ok(&slosh(&run_args(o, &["--set", "end_time=40", "--set", "structure.mass_motion.beyond_end=hold", "--until", "0.5"])));
}

/// The RMS of a run that ended at 12 s is not the 0-30 s RMS: that one is null and
/// `rms_error_deg` names the window used.
#[test]
fn the_rms_names_its_window() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    ok(&slosh(&run_args(out.to_str().unwrap(), &["--until", "12"])));
    let s = json(&out.join("summary.json"));
    assert!(s["reference"]["rms_error_deg_0_30"].is_null(), "{s}");
    let w = &s["reference"]["rms_error_deg"]["window_s"];
    assert_eq!(w[0].as_f64(), Some(0.0));
    assert!((w[1].as_f64().unwrap() - 12.0).abs() < 1e-9, "{w}");
    assert!(s["reference"]["rms_error_deg"]["value"].as_f64().unwrap() > 0.0);
}

/// `--until 0`, `-5` and `nan` were accepted silently.
#[test]
fn a_bad_until_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let o = out.to_str().unwrap();
    for u in ["0", "-5", "nan", "inf"] {
        let r = slosh(&run_args(o, &[&format!("--until={u}")]));
        assert_fails_with(&r, &["--until", "must be a finite time after 0 s"]);
    }
    assert!(!out.exists());
    ok(&slosh(&run_args(o, &["--until", "1", "--set", "end_time=3"])));
    let r = slosh(&["run", "--resume", o, "--until", "0.5", "--quiet"]);
    assert_fails_with(&r, &["--until", "after 1 s"]);
}

/// What `run` refuses from the files alone, `check` refuses: a missing reference
/// column, an unknown sub-step key.
#[test]
fn check_refuses_what_run_would() {
    let r = slosh(&["check", "cases/spheric9_empty.json", "--set", "reference.column=roll_nowhere_deg"]);
    assert_fails_with(&r, &["roll_nowhere_deg"]);
    let r = slosh(&["check", "cases/spheric9_water_linear.json", "--set", "coupling.substeps.fluidd=2"]);
    assert_fails_with(&r, &["coupling.substeps.fluidd"]);
}

/// Numbers are written as the shortest text that reads back exactly, with an
/// exponent where that is shorter: no 300-digit decimals, no runs of zeros.
#[test]
fn numbers_are_short_and_exact() {
    let r = slosh(&["check", "cases/spheric9_empty.json", "--set", "end_time=1e300"]);
    let e = stderr(&r);
    assert!(e.contains("1e300") && !e.contains("0000000000"), "{e}");
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    ok(&slosh(&run_args(out.to_str().unwrap(), &["--until", "2"])));
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    for field in text.lines().skip(1).flat_map(|l| l.split(',')) {
        // At most 17 digits, a sign, a point and an exponent; no long runs of leading zeros.
        assert!(field.len() <= 24 && !field.trim_start_matches('-').starts_with("0.00000"), "{field}");
        if !field.is_empty() {
            field.parse::<f64>().unwrap();
        }
    }
}

/// Without a terminal, a progress line (time, rate, ETA) every few seconds.
#[test]
fn progress_lines_go_to_a_log() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_slosh"))
        .args(["run", "cases/spheric9_empty.json", "--until", "3", "--out", out.to_str().unwrap()])
        .env("SLOSH_PROGRESS_SECONDS", "0")
        .current_dir(root())
        .output()
        .unwrap();
    ok(&r);
    let e = stderr(&r);
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("t = ") && l.contains("s/s, ETA")).collect();
    assert!(lines.len() > 5, "{e}");
    assert!(lines[0].contains("of 31.5 s"), "{}", lines[0]);
}

/// A prescribed roll (the structure of every verification case) checkpoints too: `--until`
/// on such a case once failed after the liquid's set-up because the law could not save
/// its state. Stopped at 1 s and resumed, the run's time series is byte-identical to one
/// run straight through.
#[test]
fn a_prescribed_roll_stops_at_until_and_resumes_exactly() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let case = "cases/verify/static_tilt_5deg_sw.json";
    ok(&slosh(&["run", case, "--quiet", "--out", a.to_str().unwrap(), "--until", "1"]));
    assert!(json(&a.join("summary.json"))["status"].as_str().unwrap().starts_with("stopped"), "{}", std::fs::read_to_string(a.join("summary.json")).unwrap());
    ok(&slosh(&["run", "--resume", a.to_str().unwrap(), "--quiet"]));
    ok(&slosh(&["run", case, "--quiet", "--out", b.to_str().unwrap()]));
    let (ta, tb) = (std::fs::read(a.join("timeseries.csv")).unwrap(), std::fs::read(b.join("timeseries.csv")).unwrap());
    assert!(ta.len() > 1000);
    assert!(ta == tb, "resumed and straight time series differ");
    assert_eq!(json(&a.join("summary.json"))["status"], "completed");
}

/// On resume `--set` may move the end (here past the first run's end, and the result is
/// the straight run's to the byte) but no key that changes the saved state: that one is
/// refused by name, as is an end before the checkpoint.
#[test]
fn a_resumed_run_can_run_on_and_refuses_to_change_its_state() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let case = "cases/verify/static_tilt_5deg_sw.json";
    let ad = a.to_str().unwrap();
    ok(&slosh(&["run", case, "--quiet", "--out", ad, "--until", "1"]));
    let o = slosh(&["run", "--resume", ad, "--quiet", "--set", "coupling.dt=0.001"]);
    assert_fails_with(&o, &["`coupling.dt` cannot change on resume", "`end_time`", "`fluid.wall_reach`"]);
    let o = slosh(&["run", "--resume", ad, "--quiet", "--set", "end_time=0.5"]);
    assert_fails_with(&o, &["`end_time` = 0.5 s", "checkpoint is at t = 1 s"]);
    ok(&slosh(&["run", "--resume", ad, "--quiet", "--until", "2.5", "--set", "end_time=3"]));
    ok(&slosh(&["run", "--resume", ad, "--quiet"]));
    ok(&slosh(&["run", case, "--quiet", "--out", b.to_str().unwrap(), "--set", "end_time=3"]));
    let (ta, tb) = (std::fs::read(a.join("timeseries.csv")).unwrap(), std::fs::read(b.join("timeseries.csv")).unwrap());
    assert!(ta == tb, "resumed-and-extended and straight time series differ");
    let s = json(&a.join("summary.json"));
    assert_eq!(s["status"], "completed");
    assert_eq!(s["end_time_s"].as_f64().unwrap(), 3.0);
    assert_eq!(s["resume_changes"], serde_json::json!([{ "at_s": 1.0, "set": "end_time=3" }]), "{s}");
}

/// A 3D tank's wall particles hold no state: a run that kept them only up to 0.3 m above
/// the bottom, resumed with all of them (the lid included), is byte for byte the run
/// that had them all from the start; a reach below the liquid is refused by name.
#[test]
fn a_3d_run_resumed_with_its_walls_added_is_the_run_with_them_all() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let (ad, bd) = (a.to_str().unwrap(), b.to_str().unwrap());
    let set = ["--set", "fluid.dimension=3", "--set", "fluid.settling_time=0", "--set", "fluid.depth_friction.enabled=false", "--set", "end_time=0.008", "--set", "output.every=1", "--quiet"];
    let mut first = vec!["run", "cases/spheric9_water.json", "--out", ad, "--until", "0.004", "--set", "fluid.wall_reach=0.3"];
    first.extend_from_slice(&set);
    ok(&slosh(&first));
    let o = slosh(&["run", "--resume", ad, "--quiet", "--set", "fluid.wall_reach=0.05"]);
    assert_fails_with(&o, &["`wall_reach` = 0.05", "above the initial liquid"]);
    ok(&slosh(&["run", "--resume", ad, "--quiet", "--set", "fluid.wall_reach=null"]));
    let mut straight = vec!["run", "cases/spheric9_water.json", "--out", bd];
    straight.extend_from_slice(&set);
    ok(&slosh(&straight));
    let (ta, tb) = (std::fs::read(a.join("timeseries.csv")).unwrap(), std::fs::read(b.join("timeseries.csv")).unwrap());
    assert_eq!(String::from_utf8_lossy(&ta).lines().count(), 6, "a header and five rows");
    assert!(ta == tb, "resumed-with-walls and straight time series differ");
    let (sa, sb) = (json(&a.join("summary.json")), json(&b.join("summary.json")));
    assert_eq!(sa["fluid"]["wall_particles"], sb["fluid"]["wall_particles"]);
    assert!(sa["fluid"]["wall_particles"].as_u64().unwrap() > 40_000, "{sa}");
}

/// `slosh run ... | head -2` panicked at the end ("failed printing to stdout: Broken
/// pipe", exit 101): with stdout and stderr closed the run goes on, exits 0 and its files
/// are whole.
#[test]
fn a_closed_stdout_or_stderr_ends_no_run() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_slosh"))
        .args(["run", "cases/spheric9_empty.json", "--set", "end_time=2", "--set", "output.plot=false", "--out", out.to_str().unwrap()])
        .env("SLOSH_PROGRESS_SECONDS", "0")
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Both pipes' readers gone before the program writes a line.
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert!(status.success(), "exit {:?}", status.code());
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "completed", "{s}");
    let t = &columns(&out.join("timeseries.csv"), &["t_s"])[0];
    assert_eq!(t.len(), 2001);
    assert_eq!(t[2000], 2.0);
}

/// Two runs into one folder: the folder is held by the first (here this test, through the
/// library), and a run, resume, study or export into it is refused at once naming the
/// holder; released, the folder is free again; the lock file of a process that has ended
/// is taken over.
#[test]
fn an_output_folder_is_held_by_one_writer_at_a_time() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let o = out.to_str().unwrap();
    let held = slosh::lock::hold(&out).unwrap();
    let me = format!("process {}", std::process::id());
    let t0 = Instant::now();
    let refused = [
        slosh(&run_args(o, &["--set", "end_time=0.5"])),
        slosh(&["run", "--resume", o, "--quiet"]),
        slosh(&["sweep", "cases/spheric9_empty.json", "--param", "end_time", "--values", "0.1,0.2", "--out", o, "--quiet"]),
        slosh(&["fmu", "export", "--out", o]),
    ];
    for r in &refused {
        assert_fails_with(r, &["is held by another slosh", &me]);
    }
    assert!(t0.elapsed() < Duration::from_secs(20), "refused at once");
    assert!(!out.join("summary.json").exists() && !out.join("timeseries.csv").exists(), "nothing written");
    drop(held);
    assert!(!out.join(slosh::lock::LOCK_FILE).exists());
    ok(&slosh(&run_args(o, &["--set", "end_time=0.5"])));
    assert!(!out.join(slosh::lock::LOCK_FILE).exists(), "released at the end");
    // A stale lock file (its process ended without removing it) is taken over.
    std::fs::write(out.join(slosh::lock::LOCK_FILE), "process 4000000 (`slosh run`), since 1970-01-01 00:00:00 UTC").unwrap();
    let r = slosh(&run_args(o, &["--set", "end_time=0.5", "--overwrite"]));
    ok(&r);
    assert!(stderr(&r).contains("has ended") && stderr(&r).contains("4000000"), "{}", stderr(&r));
}

/// Killed at any moment (SIGKILL, no chance to flush), a run leaves `timeseries.csv`
/// ending at the end of a row: no torn row that a reader would take for data.
#[test]
fn a_killed_run_leaves_no_torn_row() {
    let d = tempfile::tempdir().unwrap();
    for k in 0..3 {
        let out = d.path().join(format!("r{k}"));
        let ts = out.join("timeseries.csv");
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_slosh"))
            .args(run_args(out.to_str().unwrap(), &["--set", "end_time=1000", "--set", "structure.mass_motion.beyond_end=hold", "--set", "output.plot=false", "--force"]))
            .current_dir(root())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while std::fs::metadata(&ts).map(|m| m.len()).unwrap_or(0) < 100_000 + 37_000 * k && t0.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(5));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        let text = std::fs::read_to_string(&ts).unwrap();
        assert!(text.len() > 100_000, "{}", text.len());
        assert!(text.ends_with('\n'), "a torn last row: {:?}", &text[text.len() - 80..]);
        let n = text.lines().next().unwrap().split(',').count();
        assert!(text.lines().all(|l| l.split(',').count() == n));
    }
}

/// `slosh check` estimated 6.2 min and 160 MB for a 3D run that took 17.5 s and 15.6 MB:
/// its costs were constants from another machine. Now it measures this machine on first
/// use (stored, then taken back), says which costs it used, prints the whole check as
/// JSON with `--json`, and lands within a factor of 2 of a 2D and a 3D run's wall time
/// and peak memory; the SPH settling shows its progress as the run does.
#[test]
fn check_estimates_from_this_machines_calibration() {
    let d = tempfile::tempdir().unwrap();
    let cal = d.path().join("calibration.json");
    let slosh_with = |args: &[&str], cal: &std::ffi::OsStr| {
        std::process::Command::new(env!("CARGO_BIN_EXE_slosh"))
            .args(args)
            .env("SLOSH_CALIBRATION", cal)
            .env("SLOSH_PROGRESS_SECONDS", "0")
            .current_dir(root())
            .output()
            .unwrap()
    };
    let check_json = |args: &[&str], cal: &std::ffi::OsStr| -> serde_json::Value {
        let mut a = vec!["check", "--json"];
        a.extend_from_slice(args);
        let r = slosh_with(&a, cal);
        ok(&r);
        serde_json::from_slice(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&r.stdout)))
    };
    let two_d = ["cases/spheric9_water.json", "--set", "end_time=0.06", "--set", "fluid.settling_time=0.02", "--set", "output.plot=false"];
    let first = check_json(&two_d, cal.as_os_str());
    assert!(first["costs"]["calibrated"] == true && cal.is_file(), "{first}");
    assert!(first["estimate"]["costs_from"].as_str().unwrap().contains("measured now"), "{first}");
    let again = check_json(&two_d, cal.as_os_str());
    assert!(again["estimate"]["costs_from"].as_str().unwrap().contains("stored in"), "{again}");
    let fallback = check_json(&two_d, std::ffi::OsStr::new("none"));
    assert!(fallback["estimate"]["costs_from"].as_str().unwrap().contains("shipped costs of cases/data/machine_costs.json"), "{fallback}");
    let text = slosh_with(&["check", two_d[0]], cal.as_os_str());
    assert!(String::from_utf8_lossy(&text.stdout).contains("per-step costs:   this machine's calibration"));

    let three_d = ["cases/spheric9_water.json", "--preset", "3d", "--set", "end_time=0.01", "--set", "fluid.settling_time=0.004", "--set", "output.plot=false"];
    // On one thread: the other tests running beside this one take a second core's worth
    // from a two-thread run at times, and so from its calibration (the stored costs of
    // both thread counts are measured side by side).
    let one = |a: &[&'static str]| [a, &["--set", "fluid.threads=1"][..]].concat();
    for (k, args) in [one(&two_d), one(&three_d)].iter().enumerate() {
        // The load of the machine (the other tests among it) changes between the
        // calibration and the run: up to three tries, each calibrated just before its run.
        let mut last = String::new();
        for attempt in 0..3 {
            let cal = d.path().join(format!("calibration_{k}_{attempt}.json"));
            let est = check_json(args, cal.as_os_str())["estimate"].clone();
            let out = d.path().join(format!("run{k}_{attempt}"));
            let mut a = vec!["run", "--out", out.to_str().unwrap()];
            a.extend_from_slice(args);
            let r = slosh_with(&a, cal.as_os_str());
            ok(&r);
            let settling = stderr(&r).lines().filter(|l| l.starts_with("settling: ")).count();
            assert!(settling >= 2, "no settling progress: {}", stderr(&r));
            let s = json(&out.join("summary.json"));
            let (wall, peak) = (s["wall_time_s"].as_f64().unwrap(), s["peak_memory_mb"].as_f64().unwrap() * 1.048576);
            let (we, pe) = (est["wall_time_s"].as_f64().unwrap(), est["peak_memory_mb"].as_f64().unwrap());
            last = format!("{}D: wall {wall:.2} s, estimated {we:.2} s; peak {peak:.1} MB, estimated {pe:.1} MB", k + 2);
            eprintln!("{last}");
            assert!(pe / peak < 2.0 && peak / pe < 2.0, "{last}");
            if we / wall < 2.0 && wall / we < 2.0 {
                last.clear();
                break;
            }
        }
        assert!(last.is_empty(), "not within a factor 2 in three tries: {last}");
    }
}
