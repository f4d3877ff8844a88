//! The application as a library: a shipped case loaded and run through `slosh`'s
//! modules, without the program, against independent references.

use crate::common::*;

use slosh::case::Case;

/// The shallow-water liquid held at 5 deg stays at rest: every row's moment is the
/// liquid polygon's of `slosh_reference` (the trapezoid's in closed form, independent of
/// the solver), by the at-rest harness's bound for shallow water.
#[test]
fn a_static_tilt_run_in_the_library_gives_the_exact_moment() {
    let case = Case::load_with(&root().join("cases/verify/static_tilt_5deg_sw.json"), &[]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let r = slosh::run::run(&case, dir.path(), false).unwrap();
    assert_eq!(r.summary.status, slosh::run::Status::Completed);
    let c = r.record.expect("run::run keeps the record").columns(&["t_s", "q_fluid_nm"]).unwrap();
    assert_eq!(c[1].len(), 201);
    let rows: Vec<(f64, f64)> = c[0].iter().copied().zip(c[1].iter().copied()).collect();
    let th = 5f64.to_radians();
    let r = crate::at_rest::check(crate::at_rest::bound("shallow_water"), "slosh::run::run", &crate::at_rest::tank(), th, &rows);
    let closed = crate::at_rest::tank().moment_wet(th).unwrap();
    assert!((r.exact - closed).abs() < 1e-12 && (closed - 1.369).abs() < 5e-4, "{} {closed}", r.exact);
}

/// The linear-theory water case run by the library and by the program: the same time
/// series to the byte, and the same figures in the summary.
#[test]
fn the_library_and_the_program_give_the_same_water_run() {
    let file = root().join("cases/spheric9_water_linear.json");
    let dir = tempfile::tempdir().unwrap();
    let (lib, cli) = (dir.path().join("lib"), dir.path().join("cli"));
    let case = Case::load_with(&file, &["end_time=10".to_string()]).unwrap();
    let r = slosh::run::run(&case, &lib, false).unwrap();
    let o = slosh(&["run", file.to_str().unwrap(), "--set", "end_time=10", "--quiet", "--out", cli.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (std::fs::read(lib.join("timeseries.csv")).unwrap(), std::fs::read(cli.join("timeseries.csv")).unwrap());
    assert!(a == b, "the library's and the program's timeseries.csv differ");
    let s = slosh::run::Summary::read(&cli.join("summary.json")).unwrap();
    assert_eq!(r.summary.max_abs_phi_deg, s.max_abs_phi_deg);
    assert_eq!(r.summary.reference, s.reference);
    assert!(s.max_abs_phi_deg.and_then(|m| m.all).unwrap() > 1.0);
}

/// The in-memory record is the CSV file read back, value for value (every column, every
/// row, NaN where the file has an empty cell), for an implicit run with `coupling.csv`
/// too; an observer of the caller's sees every step and the end.
#[test]
fn the_record_is_the_written_time_series() {
    use slosh::record::Record;
    use slosh::run::{Finish, Observer, Step};
    #[derive(Default)]
    struct Count {
        steps: u64,
        rows: usize,
        finished_with: Option<usize>,
    }
    impl Observer for Count {
        fn on_step(&mut self, step: &Step) -> anyhow::Result<()> {
            self.steps += 1;
            self.rows += usize::from(step.row.is_some());
            Ok(())
        }
        fn on_finish(&mut self, end: &Finish) -> anyhow::Result<()> {
            self.finished_with = Some(end.t.len());
            Ok(())
        }
    }
    let sets = ["coupling.scheme=implicit".to_string(), "end_time=2".to_string(), "output.every=3".to_string()];
    let case = Case::load_with(&root().join("cases/verify/rigid_liquid_linear.json"), &sets).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut count = Count::default();
    let opts = slosh::run::study_options(&case, false);
    let r = slosh::run::run_observed(&case, dir.path(), &opts, &mut [&mut count]).unwrap();
    let same = |rec: &Record, file: &str| {
        let back = Record::read_csv(&dir.path().join(file)).unwrap();
        assert_eq!(rec.names(), back.names(), "{file}");
        assert_eq!(rec.len(), back.len(), "{file}");
        for n in rec.names() {
            let (a, b) = (rec.column(n).unwrap(), back.column(n).unwrap());
            assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())), "{file}: column {n}");
        }
    };
    let rec = r.record.as_ref().unwrap();
    same(rec, "timeseries.csv");
    same(r.coupling.as_ref().expect("an implicit run's coupling rows"), "coupling.csv");
    let n = case.n_steps();
    // The first row, every third step's and the last.
    assert_eq!(rec.len() as u64, 1 + n / 3 + u64::from(n % 3 != 0));
    assert_eq!((count.steps, count.rows), (n + 1, rec.len()));
    assert_eq!(count.finished_with, Some(n as usize + 1));
    assert_eq!(rec.names(), slosh::run::COLUMNS);
}
