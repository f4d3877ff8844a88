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

/// The measured record shipped inside the roll FMU by default, built into the
/// program (so that an installed `slosh` needs no copy of the repository).
const RECORD: &[u8] = include_bytes!("../cases/data/spheric9_T1-94_A100mm.csv");
/// Its file name.
const RECORD_FILE: &str = "spheric9_T1-94_A100mm.csv";

/// The FMU libraries the program carries: the bytes of `libslosh_roll_fmu.so` and
/// `libslosh_liquid_fmu.so` as Cargo built them with the program (`src/main.rs` embeds
/// them), so that a copied or installed program exports FMUs with nothing beside it.
#[derive(Clone, Copy)]
pub struct Libraries {
    /// The roll FMU's library.
    pub roll: &'static [u8],
    /// The liquid FMUs' library.
    pub liquid: &'static [u8],
}

/// A file to pack (a library, the record): the one the command line names, or the
/// embedded one written to a temporary folder (kept while this lives).
struct LibraryFile {
    path: PathBuf,
    /// The temporary folder of an embedded library, removed on drop.
    _dir: Option<Box<dyn std::any::Any>>,
}

fn library_file(lib: Option<&Path>, embedded: &[u8], file: &str) -> Result<LibraryFile> {
    match lib {
        Some(l) => Ok(LibraryFile { path: l.to_path_buf(), _dir: None }),
        None => {
            let (dir, path) = slosh_fmu::export::write_embedded_file(embedded, file).map_err(|e| anyhow::anyhow!("fmu export: {e}"))?;
            Ok(LibraryFile { path, _dir: Some(Box::new(dir)) })
        }
    }
}

/// Refuses to write over the FMUs `names` of an earlier export in `out` without `--overwrite`.
fn refuse_earlier_export(out: &Path, names: &[String], overwrite: bool) -> Result<()> {
    let there: Vec<&str> = names.iter().filter(|n| out.join(n).exists()).map(|n| n.as_str()).collect();
    if !there.is_empty() && !overwrite {
        anyhow::bail!(
            "fmu export: the folder `{}` already holds {} from an earlier export: pass --overwrite to replace {}, or choose another --out",
            out.display(),
            there.join(" and "),
            if there.len() == 1 { "it" } else { "them" }
        );
    }
    Ok(())
}

/// The slot whose component `slosh fmu export` writes as an FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Slot {
    /// The roll model (RollSdof.fmu).
    Structure,
    /// The case's liquid (SloshLiquid.fmu).
    Fluid,
}

/// `slosh fmu` subcommands.
#[derive(Subcommand)]
pub enum FmuCommand {
    /// Write the roll model's FMUs, or with `--slot fluid CASE.json` the case's liquid's.
    ///
    /// Without a case: RollSdof.fmu (FMI 2.0) and RollSdof-fmi3.fmu (FMI 3.0), the
    /// SPHERIC roll model as a co-simulation FMU.
    ///
    /// With `--slot fluid CASE.json`: SloshLiquid.fmu (FMI 2.0) and SloshLiquid-fmi3.fmu
    /// (FMI 3.0), the case's liquid (SPH in 2D or 3D, linear sloshing, shallow water or
    /// the rigid liquid) as a co-simulation FMU, its settings under resources/, the
    /// case's start, end and coupling step as its default experiment.
    ///
    /// The FMU libraries (`libslosh_roll_fmu.so`, `libslosh_liquid_fmu.so`) are built
    /// into this program, so a copied or installed `slosh` exports them as well. An
    /// earlier export in the folder is replaced only with `--overwrite`.
    Export {
        /// The case whose liquid to export (with `--slot fluid`).
        case: Option<PathBuf>,
        /// Which slot's component to export: `structure` (the roll model) or `fluid` (the case's liquid).
        #[arg(long, default_value = "structure")]
        slot: Slot,
        /// Folder to write the FMUs into.
        #[arg(long)]
        out: PathBuf,
        /// The FMU library to pack [default: the one built into this program].
        #[arg(long)]
        lib: Option<PathBuf>,
        /// Replace the FMUs of an earlier export in the folder.
        #[arg(long)]
        overwrite: bool,
        /// The mass-motion record shipped under resources/ [default: the measured SPHERIC record] (structure only).
        #[arg(long)]
        table: Option<PathBuf>,
        /// Case overrides `key.path=value` (with a case).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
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
        /// The roll FMU's library [default: the one built into this program].
        #[arg(long)]
        lib: Option<PathBuf>,
    },
}

/// The built-in measured record as a file (kept while the returned value lives).
fn default_record() -> Result<LibraryFile> {
    library_file(None, RECORD, RECORD_FILE)
}

/// Runs a `slosh fmu` subcommand with the program's FMU libraries `libs`.
pub fn run(cmd: FmuCommand, libs: &Libraries) -> Result<()> {
    match cmd {
        FmuCommand::Export { case, slot: Slot::Fluid, out, lib, overwrite, table, overrides } => {
            if table.is_some() {
                anyhow::bail!("fmu export: --table is the roll model's mass-motion record; a liquid FMU takes its settings from the case");
            }
            let Some(case) = case else {
                anyhow::bail!("fmu export --slot fluid: give the case whose liquid to export (slosh fmu export CASE.json --slot fluid --out DIR)");
            };
            for path in export_liquid(&case, &overrides, lib.as_deref(), libs.liquid, &out, overwrite)? {
                println!("{}", path.display());
            }
            Ok(())
        }
        FmuCommand::Export { case, slot: Slot::Structure, out, lib, overwrite, table, overrides } => {
            if let Some(c) = case {
                anyhow::bail!(
                    "fmu export: {}: the roll FMU is not exported from a case (its settings are FMU parameters); to export the case's liquid add --slot fluid",
                    c.display()
                );
            }
            if !overrides.is_empty() {
                anyhow::bail!("fmu export: --set needs a case (with --slot fluid)");
            }
            let names = [format!("{}.fmu", slosh_roll_interface::interface::MODEL_IDENTIFIER), format!("{}-fmi3.fmu", slosh_roll_interface::interface::MODEL_IDENTIFIER)];
            refuse_earlier_export(&out, &names, overwrite)?;
            let lib = library_file(lib.as_deref(), libs.roll, slosh_roll_interface::export::LIBRARY_FILE)?;
            let record = match table {
                Some(t) => LibraryFile { path: t, _dir: None },
                None => default_record()?,
            };
            let table = record.path.clone();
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
                let path = slosh_roll_interface::export::write_roll_fmu_version(&lib.path, &table, &out, v)
                    .map_err(|e| anyhow::anyhow!("fmu export: {e}"))?;
                println!("{}", path.display());
            }
            Ok(())
        }
        FmuCommand::Bench { steps, repeats, lib } => bench(steps, repeats.max(1), lib, libs),
    }
}

/// Writes the FMI 2.0 and 3.0 FMUs of the liquid of the case at `case_path` into `out`
/// from the library file `lib`, or else the library bytes `embedded`; returns their
/// paths. Refused, naming the case and the reason, before anything is written: a case
/// without a liquid of its own (none, a moment table, an FMU), a case the program
/// would refuse, a liquid that does not build, an earlier export in `out` without
/// `overwrite`.
pub fn export_liquid(case_path: &Path, overrides: &[String], lib: Option<&Path>, embedded: &[u8], out: &Path, overwrite: bool) -> Result<Vec<PathBuf>> {
    let case = crate::case::Case::load_with(case_path, overrides)?;
    let spec = crate::build::liquid_spec(&case)?.ok_or_else(|| {
        anyhow::anyhow!(
            "fmu export --slot fluid: {}: `fluid.model` must be one of the built-in liquids (sph, linear_sloshing, shallow_water, rigid_liquid) to be exported; this case has {}",
            case_path.display(),
            match &case.fluid {
                None => "no fluid".to_string(),
                Some(crate::case::FluidConfig::Table { .. }) => "a moment table".to_string(),
                Some(_) => "an FMU".to_string(),
            }
        )
    })?;
    let experiment = (case.start_time, case.end_time, case.coupling.dt);
    let description = slosh_liquid_fmu::description(&spec, experiment).map_err(|e| anyhow::anyhow!("fmu export --slot fluid: {}: {e}", case_path.display()))?;
    let bytes = spec.encode()?;
    let names = [format!("{}.fmu", slosh_liquid_fmu::MODEL_IDENTIFIER), format!("{}-fmi3.fmu", slosh_liquid_fmu::MODEL_IDENTIFIER)];
    refuse_earlier_export(out, &names, overwrite)?;
    let lib_file = library_file(lib, embedded, slosh_liquid_fmu::LIBRARY_FILE)?;
    let lib = &lib_file.path;
    if !lib.is_file() {
        anyhow::bail!("fmu export: {}: the FMU library does not exist", lib.display());
    }
    slosh_fmu::check_library(lib).map_err(|e| anyhow::anyhow!("fmu export: {e}"))?;
    let binary = slosh_fmu::export::stripped_library(lib)?;
    std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("fmu export: {}: {e}", out.display()))?;
    let version = env!("CARGO_PKG_VERSION");
    let about = format!(
        "It runs the liquid of the case {} exactly as slosh run builds it (the settings are resources/{}; resources/{} is a readable copy). Its roll inputs are in rad, rad/s and rad/s2, its moment Q_fluid in N.m about the roll axis O, full depth, counter-clockwise positive.",
        case.name,
        slosh_liquid_fmu::SPEC_RESOURCE,
        slosh_liquid_fmu::SPEC_JSON_RESOURCE
    );
    let mut paths = Vec::new();
    for (fmi, file, md) in [
        (FmiVersion::V2, format!("{}.fmu", slosh_liquid_fmu::MODEL_IDENTIFIER), slosh_fmu::describe::model_description_fmi2(&description, version)),
        (FmiVersion::V3, format!("{}-fmi3.fmu", slosh_liquid_fmu::MODEL_IDENTIFIER), slosh_fmu::describe::model_description_fmi3(&description, version)),
    ] {
        let resources = vec![(slosh_liquid_fmu::SPEC_RESOURCE.to_string(), bytes.clone()), (slosh_liquid_fmu::SPEC_JSON_RESOURCE.to_string(), spec.to_json().into_bytes())];
        let doc = slosh_fmu::describe::documentation_html(&description, version, fmi, &about);
        let p = slosh_fmu::describe::write_archive(&out.join(file), slosh_liquid_fmu::MODEL_IDENTIFIER, fmi, md, binary.clone(), resources, doc)
            .map_err(|e| anyhow::anyhow!("fmu export: {e}"))?;
        paths.push(p);
    }
    Ok(paths)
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

fn bench(steps: usize, repeats: usize, lib: Option<PathBuf>, libs: &Libraries) -> Result<()> {
    let shown = lib.as_ref().map(|l| l.display().to_string()).unwrap_or_else(|| "built into slosh".into());
    let lib_file = library_file(lib.as_deref(), libs.roll, slosh_roll_interface::export::LIBRARY_FILE)?;
    let lib = lib_file.path.clone();
    let record_file = default_record()?;
    let record = record_file.path.clone();
    let dir = std::env::temp_dir().join(format!("slosh-fmu-bench-{}", std::process::id()));
    let fmu_path = slosh_roll_interface::export::write_roll_fmu(&lib, &record, &dir)?;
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
        "library": shown,
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
