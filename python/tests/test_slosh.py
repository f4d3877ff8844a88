"""The Python package `slosh` (docs/python.md): runs as arrays equal to the program's
files, components written in Python against the built-in ones, failures, Ctrl-C, the
check and the studies. Only the cheap liquids (linear sloshing, the rigid liquid)."""

import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import slosh

sys.path.insert(0, str(Path(__file__).parent))
from models import RigidLiquid, SphericRoll, SphericRollWithoutSave  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WATER_LINEAR = str(ROOT / "cases" / "spheric9_water_linear.json")

#: A built-in roll driven by a sinusoidal mass beside a rigid liquid (no files needed).
RIGID = {
    "name": "rigid_liquid_py",
    "end_time": 12.0,
    "coupling": {"scheme": "explicit_serial", "dt": 0.002, "predictor": "linear"},
    "structure": {
        "model": "spheric_roll",
        "mass_motion": {"law": "sinusoid", "amplitude": 0.1, "period": 1.94, "ramp": 1.0},
        "max_substep": 0.0005,
    },
    "fluid": {"model": "rigid_liquid", "added_inertia": 2.0, "mass": 12.0, "com_x": 0.0, "com_y": -0.3},
    "output": {"plot": False},
}
RIGID_PARAMS = dict(added_inertia=2.0, mass=12.0, com_x=0.0, com_y=-0.3)


def program():
    """The `slosh` program: $SLOSH_BIN, or the one Cargo built (built here if none)."""
    if os.environ.get("SLOSH_BIN") and Path(os.environ["SLOSH_BIN"]).is_file():
        return os.environ["SLOSH_BIN"]
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for p in (target / "release" / "slosh", target / "debug" / "slosh"):
        if p.is_file():
            return str(p)
    subprocess.run(["cargo", "build", "--bin", "slosh"], cwd=ROOT, check=True)
    return str(target / "debug" / "slosh")


def read_csv(path):
    """A CSV file of the program's as float columns (an empty cell is NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    cols = {n: np.array([float(r[k]) if r[k] != "" else math.nan for r in rows[1:]]) for k, n in enumerate(names)}
    return names, cols


def same_bits(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


def test_run_equals_the_programs_timeseries_to_the_bit(tmp_path):
    out = tmp_path / "cli"
    subprocess.run([program(), "run", WATER_LINEAR, "--out", str(out), "--quiet"], check=True, capture_output=True)
    names, cli = read_csv(out / "timeseries.csv")
    rec = slosh.run(WATER_LINEAR)
    assert rec.columns == names == list(slosh.COLUMNS)
    assert len(rec) == len(cli["t_s"]) > 1000
    for n in names:
        assert rec[n].dtype == np.float64
        assert same_bits(rec[n], cli[n]), n
    summary = json.loads((out / "summary.json").read_text())
    assert rec.summary["status"] == summary["status"] == "completed"
    assert rec.summary["max_abs_phi_deg"] == summary["max_abs_phi_deg"]
    assert rec.summary["reference"] == summary["reference"]
    assert rec.out is None and rec.coupling is None


def test_without_out_nothing_is_written_and_with_out_the_files_match(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rec = slosh.run(WATER_LINEAR, set={"end_time": 2.0})
    assert list(tmp_path.iterdir()) == [], "a run without `out` writes nothing"
    assert rec["t_s"][-1] == 2.0
    out = tmp_path / "run"
    rec2 = slosh.run(WATER_LINEAR, set={"end_time": 2.0}, out=out)
    names, cols = read_csv(out / "timeseries.csv")
    assert all(same_bits(rec2[n], cols[n]) for n in names)
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    assert (out / "roll.png").is_file() and rec2.out == str(out)
    with pytest.raises(ValueError, match="already holds another run's files"):
        slosh.run(WATER_LINEAR, set={"end_time": 2.0}, out=out)
    slosh.run(WATER_LINEAR, set={"end_time": 1.0}, out=out, overwrite=True)


def test_case_errors_raise_value_error_with_the_programs_message():
    with pytest.raises(ValueError, match=r"coupling\.dt"):
        slosh.run(WATER_LINEAR, set={"coupling.dt": -1.0})
    with pytest.raises(ValueError, match="unknown field"):
        slosh.run(dict(RIGID, colour="blue"))
    with pytest.raises(ValueError, match="cannot read case file"):
        slosh.check("no/such/case.json")
    c = slosh.check(WATER_LINEAR, set={"end_time": 5.0})
    assert c["ok"] is True and c["span_s"] == 5.0 and c["estimate"]["wall_time_s"] > 0
    assert c["estimate"]["peak_memory_mb"] > 0 and "coupling steps" in c["report"]


def test_a_dict_case_from_load_case_keeps_its_files_relative_to_its_folder():
    doc = slosh.load_case(WATER_LINEAR)
    doc["end_time"] = 3.0
    a = slosh.run(doc)
    b = slosh.run(WATER_LINEAR, set={"end_time": 3.0})
    assert same_bits(a["phi_rad"], b["phi_rad"])


def test_python_roll_matches_the_builtin_roll_explicit():
    builtin = slosh.run(WATER_LINEAR)
    py = slosh.run(WATER_LINEAR, structure=SphericRoll(WATER_LINEAR))
    assert same_bits(py["t_s"], builtin["t_s"]) and py["t_s"][-1] == 31.0
    dphi = np.max(np.abs(py["phi_rad"] - builtin["phi_rad"]))
    assert dphi < 1e-9, dphi
    assert np.max(np.abs(py["q_fluid_nm"] - builtin["q_fluid_nm"])) < 1e-6
    assert np.max(np.abs(builtin["phi_rad"])) > 0.05, "the roll is not trivial"


def test_python_roll_matches_the_builtin_roll_implicit_with_save_and_restore():
    s = {"coupling.scheme": "implicit", "end_time": 10.0}
    builtin = slosh.run(WATER_LINEAR, set=s)
    py = slosh.run(WATER_LINEAR, set=s, structure=SphericRoll(WATER_LINEAR))
    assert py.summary["coupling"]["mean_iterations"] > 1.5, "the steps were repeated from saved states"
    assert py.summary["coupling"]["mean_iterations"] == builtin.summary["coupling"]["mean_iterations"]
    assert np.max(np.abs(py["phi_rad"] - builtin["phi_rad"])) < 1e-9
    assert py.coupling is not None and len(py.coupling["residual"]) == len(builtin.coupling["residual"])
    with pytest.raises(ValueError, match="cannot save its state"):
        slosh.run(WATER_LINEAR, set=s, structure=SphericRollWithoutSave(WATER_LINEAR))


@pytest.mark.parametrize("scheme", ["explicit_serial", "implicit"])
def test_python_rigid_liquid_matches_the_builtin_rigid_liquid(scheme):
    s = {"coupling.scheme": scheme}
    builtin = slosh.run(RIGID, set=s)
    py = slosh.run(RIGID, set=s, fluid=RigidLiquid(**RIGID_PARAMS))
    assert np.max(np.abs(builtin["phi_rad"])) > 0.01
    assert np.max(np.abs(py["phi_rad"] - builtin["phi_rad"])) < 1e-12
    assert np.max(np.abs(py["q_fluid_nm"] - builtin["q_fluid_nm"])) < 1e-9


def test_a_python_fluid_fills_a_case_without_one():
    case = {k: v for k, v in RIGID.items() if k != "fluid"}
    py = slosh.run(case, fluid=RigidLiquid(**RIGID_PARAMS))
    builtin = slosh.run(RIGID)
    assert np.max(np.abs(py["phi_rad"] - builtin["phi_rad"])) < 1e-12


class Failing(SphericRoll):
    """A roll whose step fails at 1 s."""

    def do_step(self, t, dt, inputs, derivatives):
        if t >= 1.0:
            raise ZeroDivisionError("the model divided by zero")
        return super().do_step(t, dt, inputs, derivatives)


def test_an_exception_in_a_python_component_ends_the_run_naming_it(tmp_path):
    out = tmp_path / "failed"
    with pytest.raises(slosh.RunFailed) as e:
        slosh.run(WATER_LINEAR, out=out, structure=Failing(WATER_LINEAR))
    msg = str(e.value)
    assert "component `structure`" in msg and "Python component `Failing`" in msg, msg
    assert "ZeroDivisionError: the model divided by zero" in msg and "t = 1" in msg, msg
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    rec = e.value.record
    assert rec.status == "failed" and "ZeroDivisionError" in rec.summary["error"]
    assert 0.98 < rec["t_s"][-1] <= 1.0 + 1e-9, "the rows up to the failed step"
    # The run's files hold what it did up to there, the record's rows.
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["error"] == rec.summary["error"]
    names, cols = read_csv(out / "timeseries.csv")
    assert all(same_bits(rec[n], cols[n]) for n in names)


def test_protocol_errors_name_the_slot_and_the_class():
    class NoStep:
        variables = [("phi", "output", "rad")]

    with pytest.raises(TypeError, match=r"structure slot's Python component `NoStep`.*do_step"):
        slosh.run(RIGID, structure=NoStep())

    class BadReturn(RigidLiquid):
        def do_step(self, t, dt, inputs, derivatives):
            return {"Q": 1.0}

    with pytest.raises(slosh.RunFailed, match="returned `Q`, which is not one of its variables"):
        slosh.run(RIGID, fluid=BadReturn(**RIGID_PARAMS))

    class InitFails(RigidLiquid):
        def initialize(self, t0, inputs):
            raise KeyError("no such thing")

    with pytest.raises(KeyError) as e:
        slosh.run(RIGID, fluid=InitFails(**RIGID_PARAMS))
    assert any("failed before its first step" in n for n in getattr(e.value, "__notes__", []))


class CtrlC(SphericRoll):
    """A roll that presses Ctrl-C (SIGINT to its own process) at 1 s."""

    def do_step(self, t, dt, inputs, derivatives):
        if abs(t - 1.0) < 1e-9:
            os.kill(os.getpid(), signal.SIGINT)
        return super().do_step(t, dt, inputs, derivatives)


def test_ctrl_c_stops_the_run_after_its_step_with_the_interrupted_summary(tmp_path):
    with pytest.raises(slosh.Interrupted) as e:
        slosh.run(WATER_LINEAR, structure=CtrlC(WATER_LINEAR))
    assert isinstance(e.value, KeyboardInterrupt)
    rec = e.value.record
    assert rec.status == "interrupted" and 1.0 <= rec.summary["end_time_s"] < 1.1
    # A run of built-in components only is stopped from its loop; with `out`, its files
    # are the interrupted run's, as `slosh run` leaves them on Ctrl-C.
    out = tmp_path / "stopped"
    default = signal.getsignal(signal.SIGINT)
    stop = threading.Event()

    def press_ctrl_c():
        # Once the run has taken SIGINT over, and a little into it.
        while not stop.is_set() and signal.getsignal(signal.SIGINT) is default:
            stop.wait(0.01)
        if not stop.wait(0.2):
            os.kill(os.getpid(), signal.SIGINT)

    presser = threading.Thread(target=press_ctrl_c)
    presser.start()
    try:
        with pytest.raises(slosh.Interrupted) as e:
            slosh.run(WATER_LINEAR, set={"end_time": 3000.0, "structure.mass_motion.beyond_end": "hold"}, out=out)
    finally:
        stop.set()
        presser.join()
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s == e.value.summary and s["checkpoint"] is True
    assert (out / "checkpoint" / "master.json").is_file()
    # The next run is not stopped by the last one's Ctrl-C.
    assert slosh.run(WATER_LINEAR, set={"end_time": 1.0}).status == "completed"


def test_the_studies_return_their_tables(tmp_path):
    t = slosh.stability(RIGID, "ratio", [0.2, 2.0])
    assert t.columns[:3] == ["value", "x", "stable"] and len(t) == 2
    assert list(t["stable"]) == [True, False] and t["growth_rate_1_s"].dtype == np.float64
    s = slosh.sweep(WATER_LINEAR, "structure.params.K_df", [0.3, 0.54], set={"end_time": 5.0}, out=tmp_path / "sweep")
    assert list(s["value"]) == ["0.3", "0.54"] and list(s["status"]) == ["completed"] * 2
    assert s["max_abs_phi_deg_all"][0] > s["max_abs_phi_deg_all"][1]
    assert (tmp_path / "sweep" / "sweep.csv").is_file()


def test_to_pandas():
    pd = pytest.importorskip("pandas")
    rec = slosh.run(RIGID, set={"end_time": 1.0})
    df = rec.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == rec.columns and len(df) == len(rec)


def test_validate_returns_the_merged_study(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    v = slosh.validate(["linear"], ["water"], program=program(), out=tmp_path / "v", jobs=2)
    rows = v["rows"]
    assert isinstance(rows, slosh.Table) and len(rows) >= 9
    assert set(rows["model"]) == {"linear"} and set(rows["liquid"]) == {"water"}
    assert "max_0_30" in set(rows["quantity"])
    assert all(s == "completed" for s in v["outcomes"]["status"])
    assert v["measured"]["water"][1] == pytest.approx(9.25, abs=0.01)
    on_disk = json.loads((tmp_path / "v" / "validation.json").read_text())
    assert [r["quantity"] for r in on_disk["rows"]] == list(rows["quantity"])
    with pytest.raises(ValueError, match="unknown name `lstm`"):
        slosh.validate(["lstm"], ["water"], program=program())
