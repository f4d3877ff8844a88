//! Issue 12 §6: bad input tried for you. A property test mutates the shipped case
//! files (drops and duplicates fields, changes types and signs, puts in NaN, huge and
//! tiny numbers, cuts tables) and runs `slosh check` and a short `slosh run` on each:
//! the program never panics, never aborts or hangs, exits 0, 1 or 2, and never leaves
//! a folder whose files disagree. A fixed number of cases from a fixed seed.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering::SeqCst};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use serde_json::Value;

use crate::common::*;

/// How many mutated cases the suite tries.
const CASES: u32 = 128;

/// The shipped cases tried, and whether a short run is tried too (the SPH case only
/// checks: its settling alone takes seconds).
const SHIPPED: [(&str, bool); 4] = [
    ("cases/spheric9_empty.json", true),
    ("cases/spheric9_water_linear.json", true),
    ("cases/sinusoid_mass.json", true),
    ("cases/spheric9_water.json", false),
];

/// Raw JSON text put in place of a value: NaN (not JSON), huge and tiny numbers,
/// integers past u32 and u64, strings that look like numbers.
const SPECIALS: [&str; 14] = [
    "NaN",
    "1e300",
    "-1e300",
    "1e-300",
    "0",
    "-0.0",
    "1000000000",
    "4294967296",
    "18446744073709551615",
    "1e20",
    "\"NaN\"",
    "\"inf\"",
    "-1",
    "0.5",
];

/// Factors of [`Mutation::Scale`].
const SCALES: [f64; 6] = [0.1, 0.5, 0.9, 1.1, 2.0, 10.0];

#[derive(Clone, Debug)]
enum Mutation {
    /// Remove a field or an array element.
    Drop(usize),
    /// Write a field twice (the second time with a special value).
    Duplicate(usize, usize),
    /// Replace a value by one of another type.
    Retype(usize, u8),
    /// Negate a number.
    Negate(usize),
    /// Scale a number (mild changes that still check, so the runs are tried too).
    Scale(usize, usize),
    /// Replace a number by a special.
    Special(usize, usize),
    /// Cut a table the case names to some rows, perhaps in the middle of a line.
    CutTable(usize, usize, bool),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Drop),
        (any::<usize>(), 0..SPECIALS.len()).prop_map(|(p, k)| Mutation::Duplicate(p, k)),
        (any::<usize>(), 0..6u8).prop_map(|(p, k)| Mutation::Retype(p, k)),
        any::<usize>().prop_map(Mutation::Negate),
        (any::<usize>(), 0..SCALES.len()).prop_map(|(p, k)| Mutation::Scale(p, k)),
        (any::<usize>(), 0..SCALES.len()).prop_map(|(p, k)| Mutation::Scale(p, k)),
        (any::<usize>(), 0..SPECIALS.len()).prop_map(|(p, k)| Mutation::Special(p, k)),
        (any::<usize>(), 0..7usize, any::<bool>()).prop_map(|(p, r, mid)| Mutation::CutTable(p, r, mid)),
    ]
}

#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn paths(v: &Value, here: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                here.push(Seg::Key(k.clone()));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                here.push(Seg::Index(i));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    let mut node = v;
    for s in path {
        node = match s {
            Seg::Key(k) => node.get_mut(k.as_str())?,
            Seg::Index(i) => node.get_mut(*i)?,
        };
    }
    Some(node)
}

/// A value written as raw text.
fn raw(text: &str) -> Value {
    Value::String(format!("\u{0}RAW{text}"))
}

/// JSON text of `v`, with raw values as they are and the field at `dup` written twice.
fn write(v: &Value, here: &mut Vec<Seg>, dup: Option<(&[Seg], &str)>, out: &mut String) {
    match v {
        Value::String(s) if s.starts_with("\u{0}RAW") => out.push_str(&s[4..]),
        Value::Object(m) => {
            out.push('{');
            let mut first = true;
            for (k, x) in m {
                here.push(Seg::Key(k.clone()));
                let mut one = |out: &mut String, val: Option<&str>| {
                    if !first {
                        out.push(',');
                    }
                    first = false;
                    out.push_str(&serde_json::to_string(k).unwrap());
                    out.push(':');
                    match val {
                        Some(t) => out.push_str(t),
                        None => write(x, &mut here.clone(), dup, out),
                    }
                };
                one(out, None);
                if let Some((p, t)) = dup {
                    if p == here.as_slice() {
                        one(out, Some(t));
                    }
                }
                here.pop();
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                here.push(Seg::Index(i));
                write(x, here, dup, out);
                here.pop();
            }
            out.push(']');
        }
        other => out.push_str(&serde_json::to_string(other).unwrap()),
    }
}

/// Makes every `file` absolute (the mutated case lives in a temporary folder).
fn absolute_files(v: &mut Value, dir: &Path) {
    match v {
        Value::Object(m) => {
            for (k, x) in m.iter_mut() {
                if k == "file" {
                    if let Value::String(s) = x {
                        *s = dir.join(&*s).to_string_lossy().into_owned();
                    }
                } else {
                    absolute_files(x, dir);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| absolute_files(x, dir)),
        _ => {}
    }
}

/// The mutated case text.
fn mutate(case: &str, muts: &[Mutation], dir: &Path) -> String {
    let path = root().join(case);
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    absolute_files(&mut v, path.parent().unwrap());
    let mut dup: Option<(Vec<Seg>, String)> = None;
    for (n, m) in muts.iter().enumerate() {
        let mut all = Vec::new();
        paths(&v, &mut Vec::new(), &mut all);
        if all.is_empty() {
            break;
        }
        let numbers: Vec<Vec<Seg>> = all.iter().filter(|p| get_mut(&mut v, p).is_some_and(|x| x.is_number())).cloned().collect();
        let files: Vec<Vec<Seg>> = all.iter().filter(|p| matches!(p.last(), Some(Seg::Key(k)) if k == "file")).cloned().collect();
        let pick = |list: &[Vec<Seg>], i: usize| if list.is_empty() { all[i % all.len()].clone() } else { list[i % list.len()].clone() };
        match m {
            Mutation::Drop(i) => {
                let p = &all[i % all.len()];
                let (last, parent) = p.split_last().unwrap();
                match (get_mut(&mut v, parent), last) {
                    (Some(Value::Object(o)), Seg::Key(k)) => {
                        o.remove(k);
                    }
                    (Some(Value::Array(a)), Seg::Index(i)) => {
                        a.remove(*i);
                    }
                    _ => {}
                }
            }
            Mutation::Duplicate(i, k) => {
                let p = all[i % all.len()].clone();
                if matches!(p.last(), Some(Seg::Key(_))) {
                    dup = Some((p, SPECIALS[*k].to_string()));
                }
            }
            Mutation::Retype(i, k) => {
                let p = all[i % all.len()].clone();
                let new = match k {
                    0 => Value::String("x".into()),
                    1 => Value::Bool(true),
                    2 => serde_json::json!([]),
                    3 => serde_json::json!({}),
                    4 => Value::Null,
                    _ => serde_json::json!(1),
                };
                *get_mut(&mut v, &p).unwrap() = new;
            }
            Mutation::Negate(i) => {
                let p = pick(&numbers, *i);
                let x = get_mut(&mut v, &p).unwrap();
                if let Some(f) = x.as_f64() {
                    *x = serde_json::json!(-f);
                }
            }
            Mutation::Scale(i, k) => {
                let p = pick(&numbers, *i);
                let x = get_mut(&mut v, &p).unwrap();
                if let Some(f) = x.as_f64() {
                    *x = if x.is_u64() { serde_json::json!(((f * SCALES[*k]).round() as u64).max(1)) } else { serde_json::json!(f * SCALES[*k]) };
                }
            }
            Mutation::Special(i, k) => {
                let p = pick(&numbers, *i);
                *get_mut(&mut v, &p).unwrap() = raw(SPECIALS[*k]);
            }
            Mutation::CutTable(i, rows, mid) => {
                let p = pick(&files, *i);
                let x = get_mut(&mut v, &p).unwrap();
                if let Some(src) = x.as_str().map(PathBuf::from).filter(|s| s.is_file()) {
                    let text = std::fs::read_to_string(&src).unwrap();
                    let keep = [0, 1, 2, 5, 40, 400, 31000][*rows];
                    let mut cut: String = text.lines().take(keep + 1).map(|l| format!("{l}\n")).collect();
                    if *mid && cut.len() > 10 {
                        cut.truncate(cut.len() - 7);
                    }
                    let dst = dir.join(format!("cut{n}.csv"));
                    std::fs::write(&dst, cut).unwrap();
                    *x = Value::String(dst.to_string_lossy().into_owned());
                }
            }
        }
    }
    let mut out = String::new();
    write(&v, &mut Vec::new(), dup.as_ref().map(|(p, t)| (p.as_slice(), t.as_str())), &mut out);
    out
}

/// Runs slosh, killing it after `limit`; (exit code, stderr), or an error for a hang
/// or a signal.
fn slosh_within(args: &[&str], limit: Duration) -> Result<(i32, String), String> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_slosh"))
        .args(args)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let t = Instant::now();
    loop {
        if let Some(_status) = child.try_wait().map_err(|e| e.to_string())? {
            let out = child.wait_with_output().map_err(|e| e.to_string())?;
            let err = String::from_utf8_lossy(&out.stderr).into_owned();
            return match out.status.code() {
                Some(c) => Ok((c, err)),
                None => Err(format!("killed by a signal ({:?}): {err}", out.status)),
            };
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("still running after {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The files of a run folder agree with each other.
fn folder_agrees(out: &Path, code: i32) -> Result<(), String> {
    if !out.exists() {
        return Ok(());
    }
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).map_err(|e| format!("a folder without summary.json: {e}"))?)
        .map_err(|e| format!("summary.json: {e}"))?;
    let status = summary["status"].as_str().unwrap_or("");
    match code {
        0 => {
            if !(status == "completed" || status.starts_with("stopped")) {
                return Err(format!("exit 0 with status {status:?}"));
            }
        }
        _ => {
            if status != "failed" {
                return Err(format!("exit {code} with status {status:?}"));
            }
        }
    }
    let ts = out.join("timeseries.csv");
    if ts.exists() {
        let mut rdr = csv::Reader::from_path(&ts).map_err(|e| e.to_string())?;
        let mut t_last = f64::NEG_INFINITY;
        for r in rdr.records() {
            let r = r.map_err(|e| format!("timeseries.csv: {e}"))?;
            let t: f64 = r[0].parse().map_err(|e| format!("timeseries.csv t {:?}: {e}", &r[0]))?;
            if !(t > t_last) {
                return Err(format!("time goes from {t_last} to {t}"));
            }
            t_last = t;
        }
        if let Some(end) = summary["end_time_s"].as_f64() {
            if code == 0 && t_last != end {
                return Err(format!("summary ends at {end} s, timeseries.csv at {t_last} s"));
            }
        }
    } else if code == 0 {
        return Err("a completed run without timeseries.csv".into());
    }
    let cp = out.join("checkpoint/master.json");
    if cp.exists() {
        let m: Value = serde_json::from_str(&std::fs::read_to_string(&cp).unwrap()).map_err(|e| e.to_string())?;
        if m["run_id"] != summary["run_id"] {
            return Err(format!("checkpoint of run {} beside summary of run {}", m["run_id"], summary["run_id"]));
        }
    }
    Ok(())
}

/// Counts: cases, checks passed, runs that exited 0, runs that failed with a folder.
#[derive(Default)]
struct Tally {
    cases: AtomicU32,
    check_ok: AtomicU32,
    run_ok: AtomicU32,
    run_failed_with_folder: AtomicU32,
}

fn check_one(case: usize, muts: &[Mutation], work: &Path, tally: &Tally) -> Result<(), TestCaseError> {
    let k = tally.cases.fetch_add(1, SeqCst) + 1;
    let dir = work.join(format!("m{k}"));
    std::fs::create_dir_all(&dir).unwrap();
    let (shipped, runs) = SHIPPED[case];
    let text = mutate(shipped, muts, &dir);
    let file = dir.join("case.json");
    std::fs::write(&file, &text).unwrap();
    let f = file.to_str().unwrap();
    let ctx = |what: &str, e: &str| TestCaseError::fail(format!("{what} of {shipped} with {muts:?}: {e}\ncase: {text}"));
    let accept = |what: &str, code: i32, err: &str| -> Result<(), TestCaseError> {
        if ![0, 1, 2].contains(&code) {
            return Err(ctx(what, &format!("exit {code}: {err}")));
        }
        if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
            return Err(ctx(what, err));
        }
        Ok(())
    };
    let (code, err) = slosh_within(&["check", f], Duration::from_secs(30)).map_err(|e| ctx("check", &e))?;
    accept("check", code, &err)?;
    if code == 0 {
        tally.check_ok.fetch_add(1, SeqCst);
    }
    if runs {
        let out = dir.join("run");
        let o = out.to_str().unwrap();
        let (code, err) = slosh_within(&["run", f, "--until", "0.3", "--quiet", "--out", o], Duration::from_secs(30)).map_err(|e| ctx("run", &e))?;
        accept("run", code, &err)?;
        folder_agrees(&out, code).map_err(|e| ctx("run", &e))?;
        if code == 0 {
            tally.run_ok.fetch_add(1, SeqCst);
        } else if out.exists() {
            tally.run_failed_with_folder.fetch_add(1, SeqCst);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// Unmutated, the writer gives back the shipped cases, which check.
#[test]
fn the_unmutated_cases_check() {
    let d = tempfile::tempdir().unwrap();
    for (case, _) in SHIPPED {
        let f = d.path().join("case.json");
        std::fs::write(&f, mutate(case, &[], d.path())).unwrap();
        let (code, err) = slosh_within(&["check", f.to_str().unwrap()], Duration::from_secs(30)).unwrap();
        assert_eq!(code, 0, "{case}: {err}");
    }
}

#[test]
fn mutated_shipped_cases_never_panic_abort_or_corrupt() {
    let work = tempfile::tempdir().unwrap();
    let config = Config { cases: CASES, failure_persistence: None, max_shrink_iters: 64, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let strategy = (0..SHIPPED.len(), prop::collection::vec(mutation(), 1..3));
    let tally = Tally::default();
    let t = Instant::now();
    let result = runner.run(&strategy, |(case, muts)| check_one(case, &muts, work.path(), &tally));
    eprintln!(
        "{} mutated cases in {:.1} s: {} passed check, {} short runs completed, {} failed after starting",
        tally.cases.load(SeqCst),
        t.elapsed().as_secs_f64(),
        tally.check_ok.load(SeqCst),
        tally.run_ok.load(SeqCst),
        tally.run_failed_with_folder.load(SeqCst)
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}
