//! Running a plan's samples: as child processes, `--jobs` at a time, or written out as a
//! job array (`--write-jobs`) whose lines run one sample each (`--run-sample`).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{anyhow, bail, Context, Result};

use crate::run::{Status, Summary};
use super::plan::{Plan, Sample};

pub(super) fn sample_dir(out: &Path, id: &str) -> PathBuf {
    out.join("samples").join(id)
}

/// Single-quotes an argument for a POSIX shell.
fn shell_quote(a: &str) -> String {
    if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c)) {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', r"'\''"))
    }
}

/// The `slosh run` arguments of a sample.
fn run_args(smp: &Sample, out: &Path) -> Vec<String> {
    let mut a = vec!["run".to_string(), smp.case.display().to_string()];
    for o in &smp.overrides {
        a.push("--set".into());
        a.push(o.clone());
    }
    a.extend(["--out".to_string(), sample_dir(out, &smp.id).display().to_string(), "--quiet".into(), "--overwrite".into()]);
    if let Some(c) = smp.checkpoint_every {
        a.push("--checkpoint-every".into());
        a.push(c.to_string());
    }
    a
}

fn absolute(p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(p)).unwrap_or_else(|_| p.to_path_buf())
    }
}

/// Makes the plan's paths absolute, so its commands run from any folder.
fn absolute_plan(mut p: Plan) -> Plan {
    p.record = absolute(&p.record);
    for s in &mut p.samples {
        s.case = absolute(&s.case);
    }
    p
}

fn write_plan(plan: &Plan, out: &Path) -> Result<()> {
    let f = out.join("plan.json");
    std::fs::write(&f, serde_json::to_string_pretty(plan)? + "\n").with_context(|| format!("cannot write `{}`", f.display()))
}

/// A sample already run for exactly this spec (its `sample.json` and a completed summary).
fn already_done(smp: &Sample, dir: &Path) -> bool {
    let same = std::fs::read_to_string(dir.join("sample.json")).ok().and_then(|t| serde_json::from_str::<Sample>(&t).ok()).is_some_and(|s| &s == smp);
    let done = Summary::in_folder(dir).is_some_and(|s| s.status == Status::Completed);
    same && done
}

/// Writes the job array: `FILE` (one `slosh run` command a line, line k is task k),
/// `FILE.sbatch` (a Slurm array script running line `$SLURM_ARRAY_TASK_ID`), and the
/// plan in `out/plan.json` for `--merge out`.
pub fn write_jobs(plan: &Plan, out: &Path, file: &Path) -> Result<usize> {
    let plan = absolute_plan(plan.clone());
    let out = absolute(out);
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create `{}`", out.display()))?;
    write_plan(&plan, &out)?;
    let exe = program()?;
    let mut text = String::new();
    let mut n = 0;
    for smp in plan.samples.iter().filter(|s| s.run || s.stored.is_none()) {
        let dir = sample_dir(&out, &smp.id);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
        std::fs::write(dir.join("sample.json"), serde_json::to_string_pretty(smp)?)?;
        // A plain command, no JSON and no shell syntax on the line: `--run-sample` keeps
        // a completed run and continues an interrupted one from its checkpoint, so a task
        // run again (a resubmitted or requeued job) does not start over.
        let plan_file = out.join("plan.json");
        text += &format!("{} validate spheric9 --run-sample {} {}\n", shell_quote(&exe.display().to_string()), shell_quote(&plan_file.display().to_string()), shell_quote(&smp.id));
        n += 1;
    }
    std::fs::write(file, &text).with_context(|| format!("cannot write `{}`", file.display()))?;
    let sbatch = format!(
        "#!/bin/sh\n# A Slurm job array of the {n} samples of `slosh validate spheric9`; then `slosh validate spheric9 --merge {}`.\n#SBATCH --array=1-{n}\n#SBATCH --cpus-per-task=2\n#SBATCH --job-name=slosh-validate\nsed -n \"${{SLURM_ARRAY_TASK_ID}}p\" {} | sh\n",
        out.display(),
        shell_quote(&absolute(file).display().to_string())
    );
    let sb = PathBuf::from(format!("{}.sbatch", file.display()));
    std::fs::write(&sb, sbatch).with_context(|| format!("cannot write `{}`", sb.display()))?;
    Ok(n)
}

/// Runs one sample of a written plan (a line of `--write-jobs`): kept when it completed
/// with the same spec, continued from its checkpoint when one is there, else run.
/// Returns what it did (`kept`, `resumed`, `ran`).
pub fn run_sample(plan_file: &Path, id: &str) -> Result<&'static str> {
    let text = std::fs::read_to_string(plan_file).with_context(|| format!("--run-sample: cannot read the plan `{}`", plan_file.display()))?;
    let plan: Plan = serde_json::from_str(&text).map_err(|e| anyhow!("--run-sample: `{}`: {e}", plan_file.display()))?;
    let smp = plan.samples.iter().find(|s| s.id == id).ok_or_else(|| anyhow!("--run-sample: the plan `{}` has no sample `{id}`", plan_file.display()))?;
    let out = plan_file.parent().map(Path::to_path_buf).unwrap_or_default();
    let dir = sample_dir(&out, id);
    if already_done(smp, &dir) {
        return Ok("kept");
    }
    let exe = program()?;
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    let (args, what) = if dir.join("checkpoint").is_dir() {
        (vec!["run".to_string(), "--resume".into(), dir.display().to_string(), "--quiet".into()], "resumed")
    } else {
        std::fs::write(dir.join("sample.json"), serde_json::to_string_pretty(smp)?)?;
        (run_args(smp, &out), "ran")
    };
    let st = Command::new(&exe).args(&args).status().with_context(|| format!("cannot start `{}` for sample `{id}`", exe.display()))?;
    if !st.success() {
        bail!("sample `{id}` failed ({st}); its folder: `{}`", dir.display());
    }
    Ok(what)
}

/// The `slosh` program the samples run as: `$SLOSH_PROGRAM` where set (a program that
/// embeds the library, such as the Python package, is not `slosh` itself), else this one.
pub fn program() -> Result<PathBuf> {
    match std::env::var_os("SLOSH_PROGRAM") {
        Some(p) => Ok(PathBuf::from(p)),
        None => std::env::current_exe().context("the program's own path"),
    }
}

/// Runs the plan's runnable samples, `jobs` at a time, each as a `slosh run` child
/// process ([`program`]); a sample already run with the same spec is kept. Returns the failures.
pub fn run_samples(plan: &Plan, out: &Path, jobs: usize, verbose: bool) -> Result<Vec<String>> {
    let plan = absolute_plan(plan.clone());
    let out = absolute(out);
    write_plan(&plan, &out)?;
    let exe = program()?;
    let todo: Vec<&Sample> = plan.samples.iter().filter(|s| s.run).collect();
    let mut queue = todo.iter().copied().filter(|s| !already_done(s, &sample_dir(&out, &s.id))).collect::<std::collections::VecDeque<_>>();
    if verbose {
        eprintln!("validate: {} samples to run ({} kept from an earlier run), {jobs} at a time", queue.len(), todo.len() - queue.len());
    }
    let total = queue.len();
    let mut running: Vec<(String, std::process::Child)> = Vec::new();
    let mut failed = Vec::new();
    let mut finished = 0;
    while !queue.is_empty() || !running.is_empty() {
        while running.len() < jobs.max(1) {
            let Some(smp) = queue.pop_front() else { break };
            if crate::run::INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
                queue.clear();
                break;
            }
            let dir = sample_dir(&out, &smp.id);
            std::fs::create_dir_all(&dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
            std::fs::write(dir.join("sample.json"), serde_json::to_string_pretty(smp)?)?;
            let log = std::fs::File::create(dir.join("run.log"))?;
            let child = Command::new(&exe)
                .args(run_args(smp, &out))
                .stdout(log.try_clone()?)
                .stderr(log)
                .spawn()
                .with_context(|| format!("cannot start `{}` for sample `{}`", exe.display(), smp.id))?;
            running.push((smp.id.clone(), child));
        }
        let mut k = 0;
        while k < running.len() {
            if let Some(st) = running[k].1.try_wait()? {
                let (id, _) = running.swap_remove(k);
                finished += 1;
                if !st.success() {
                    failed.push(id.clone());
                }
                if verbose {
                    eprintln!("validate: {finished}/{total} {id} {}", if st.success() { "done" } else { "FAILED (see its run.log)" });
                }
            } else {
                k += 1;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    Ok(failed)
}
