//! `slosh fmu ...`: FMU export and the FMU step benchmark (import is a case file's
//! `"model": "fmu"` structure).

use std::path::{Path, PathBuf};

use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;
use clap::Subcommand;
use slosh_coupler::Component;
use slosh_fmu::export::FmiVersion;
use slosh_structure::{RollParams, SphericRoll, StructureComponent, TableColumns, Tabulated};

/// The measured record shipped inside the FMU, relative to the repository.
const RECORD: &str = "cases/data/spheric9_T1-94_A100mm.csv";

/// `slosh fmu` subcommands.
#[derive(Subcommand)]
pub enum FmuCommand {
    /// Write RollSdof.fmu (FMI 2.0) and RollSdof-fmi3.fmu (FMI 3.0): the SPHERIC roll
    /// model as a co-simulation FMU.
    ///
    /// The FMU's library is the workspace's `libslosh_roll_fmu.so`, which Cargo builds
    /// with `slosh` and leaves next to it (target/<profile>/ or its deps/).
    Export {
        /// Folder to write the FMUs into.
        #[arg(long)]
        out: PathBuf,
        /// The FMU library [default: found next to this program].
        #[arg(long)]
        lib: Option<PathBuf>,
        /// The mass-motion record shipped under resources/ [default: the measured SPHERIC record].
        #[arg(long)]
        table: Option<PathBuf>,
    },
    /// Time per step of the exported FMU through the importer against the native model
    /// (the empty tank driven by the measured record, Q_fluid = 0, 1 ms steps).
    Bench {
        /// Steps per timed run (31 500 = the whole record).
        #[arg(long, default_value_t = 31_500)]
        steps: usize,
        /// Timed runs of each; the fastest counts.
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// The FMU library [default: found next to this program].
        #[arg(long)]
        lib: Option<PathBuf>,
    },
}

fn default_record() -> PathBuf {
    let here = PathBuf::from(RECORD);
    if here.is_file() {
        here
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORD)
    }
}

/// Runs a `slosh fmu` subcommand.
pub fn run(cmd: FmuCommand) -> Result<()> {
    match cmd {
        FmuCommand::Export { out, lib, table } => {
            let lib = match lib {
                Some(l) => l,
                None => slosh_fmu::export::find_roll_library()?,
            };
            let table = table.unwrap_or_else(default_record);
            // The FMU reads the table at initialisation: one it would refuse there (a
            // missing column, a time that does not increase, a value that is not a
            // number) is refused here, naming the file and the line. A file that cannot
            // be read is left to the export, whose message names it.
            if table.is_file() {
                Tabulated::from_csv(&table, &TableColumns::default()).map_err(|e| anyhow::anyhow!("fmu export: the --table the FMU would drive its mass with: {e}"))?;
            }
            for v in [FmiVersion::V2, FmiVersion::V3] {
                // The error names the file at fault (the library, the table or the output
                // folder) and the OS's reason once.
                let path = slosh_fmu::export::write_roll_fmu_version(&lib, &table, &out, v)
                    .map_err(|e| anyhow::anyhow!("fmu export: {e}"))?;
                println!("{}", path.display());
            }
            Ok(())
        }
        FmuCommand::Bench { steps, repeats, lib } => bench(steps, repeats.max(1), lib),
    }
}

/// One timed run: set the input, step, read the roll angle, `steps` times; seconds per step.
fn time_steps(c: &mut dyn Component, steps: usize, dt: f64) -> Result<(f64, f64)> {
    let t0 = Instant::now();
    let mut phi = 0.0;
    for k in 0..steps {
        c.set_real(0, 0.0)?;
        c.do_step(k as f64 * dt, dt)?;
        phi = c.get_real(1)?;
    }
    Ok((t0.elapsed().as_secs_f64() / steps as f64, phi))
}

fn bench(steps: usize, repeats: usize, lib: Option<PathBuf>) -> Result<()> {
    let lib = match lib {
        Some(l) => l,
        None => slosh_fmu::export::find_roll_library()?,
    };
    let record = default_record();
    let dir = std::env::temp_dir().join(format!("slosh-fmu-bench-{}", std::process::id()));
    let fmu_path = slosh_fmu::export::write_roll_fmu(&lib, &record, &dir)?;
    let dt = 1e-3;
    let table = Arc::new(Tabulated::from_csv(&record, &TableColumns::default())?);
    let (mut best_native, mut best_fmu) = (f64::INFINITY, f64::INFINITY);
    let (mut phi_native, mut phi_fmu) = (0.0, 0.0);
    for _ in 0..repeats {
        let model = SphericRoll::new(RollParams::default(), table.clone(), 0.0, 0.0, 0.0, 5e-4)?;
        let mut native = StructureComponent::new("native", model);
        native.initialize(0.0)?;
        let (s, p) = time_steps(&mut native, steps, dt)?;
        best_native = best_native.min(s);
        phi_native = p;
        let mut fmu = slosh_fmu::FmuComponent::new("fmu", &fmu_path, &slosh_fmu::ImportOptions::default())?;
        fmu.initialize(0.0)?;
        let (s, p) = time_steps(&mut fmu, steps, dt)?;
        best_fmu = best_fmu.min(s);
        phi_fmu = p;
    }
    let _ = std::fs::remove_dir_all(&dir);
    if phi_native.to_bits() != phi_fmu.to_bits() {
        anyhow::bail!("the FMU and the native model disagree after {steps} steps: phi = {phi_fmu} vs {phi_native}");
    }
    let report = serde_json::json!({
        "steps": steps,
        "repeats": repeats,
        "native_us_per_step": best_native * 1e6,
        "fmu_us_per_step": best_fmu * 1e6,
        "fmu_over_native": best_fmu / best_native,
        "final_phi_rad": phi_native,
        "library": lib,
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
