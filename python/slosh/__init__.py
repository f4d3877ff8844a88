"""slosh from Python: the co-simulation of the SPHERIC Test 9 sloshing tank as a library.

``slosh.run(case)`` runs a case in the Rust library (the GIL released while it works) and
returns its :class:`Record`: every column of ``timeseries.csv`` as a numpy array, the
``summary.json`` content as ``.summary``. Components written in Python take the structure
or the fluid slot (``slosh.run(case, structure=obj)``) and are coupled by the same
co-simulation loop and schemes as the built-in ones. docs/python.md is the guide.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
from collections import namedtuple
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _slosh

__all__ = [
    "COLUMNS",
    "Variable",
    "Record",
    "Table",
    "RunFailed",
    "Interrupted",
    "load_case",
    "run",
    "check",
    "mass_motion",
    "stability",
    "sweep",
    "validate",
]

#: The columns of a run's record, in ``timeseries.csv`` order.
COLUMNS = tuple(_slosh.COLUMNS)


class Variable(namedtuple("Variable", "name causality unit description start", defaults=("", "", 0.0))):
    """One variable of a component written in Python.

    ``causality`` is ``"parameter"``, ``"input"``, ``"output"`` or ``"local"``; ``unit``
    as FMI writes units (``"rad"``, ``"N.m"``); ``start`` the value the coupler reads before
    the component returns one. A plain tuple of the same fields (two to five) does as well.
    """


class RunFailed(RuntimeError):
    """A run that failed after its first step; ``.record`` holds its rows so far and
    ``.summary`` its summary (status ``failed``). A Python component's exception that made
    it fail is the ``__cause__``."""

    def __init__(self, message: str, record: "Record"):
        super().__init__(message)
        self.record = record
        self.summary = record.summary


class Interrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C (SIGINT) after the step it was in, as ``slosh run`` stops:
    ``.record`` holds the rows up to there, ``.summary`` the summary (status
    ``interrupted``)."""

    def __init__(self, message: str, record: "Record"):
        super().__init__(message)
        self.record = record
        self.summary = record.summary


class _Columns:
    """Named columns of equal length, as numpy arrays (the base of Record and Table)."""

    def __init__(self, columns: Sequence[str], arrays: Sequence[Any]):
        self._names = list(columns)
        self._data = dict(zip(self._names, arrays))

    @property
    def columns(self) -> list:
        """The column names, in order."""
        return list(self._names)

    def __getitem__(self, name: str):
        try:
            return self._data[name]
        except KeyError:
            raise KeyError(f"no column {name!r} (the columns: {', '.join(self._names)})") from None

    def __contains__(self, name: object) -> bool:
        return name in self._data

    def __len__(self) -> int:
        return len(self._data[self._names[0]]) if self._names else 0

    def keys(self):
        """The column names (so that ``dict(record)`` works)."""
        return list(self._names)

    def to_pandas(self):
        """The columns as a pandas DataFrame (pandas must be installed)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas() needs pandas: pip install pandas") from e
        return pd.DataFrame({n: self._data[n] for n in self._names}, columns=self._names)


class Record(_Columns):
    """The record of a run: ``rec["phi_rad"]`` and every other column of ``timeseries.csv``
    as a float64 numpy array (the same numbers to the bit), ``rec.columns``, ``rec.summary``
    (the ``summary.json`` content as a dict), ``rec.coupling`` (the rows of
    ``coupling.csv`` for implicit schemes, else None), ``rec.out`` (the output folder, or
    None for a run in memory)."""

    def __init__(self, columns, arrays, summary: dict, coupling: Optional[_Columns] = None, out: Optional[str] = None):
        super().__init__(columns, arrays)
        self.summary = summary
        self.coupling = coupling
        self.out = out

    @property
    def status(self) -> str:
        """The summary's status: ``completed``, ``interrupted``, ``failed``..."""
        return self.summary.get("status", "")

    def __repr__(self) -> str:
        return f"<slosh.Record {self.summary.get('case', '?')}: {len(self)} rows, {self.status}>"


class Table(_Columns):
    """A study's table: ``.rows`` (one dict per point), ``t["stable"]`` a column as a numpy
    array (numbers as float64 with NaN for none, others as objects), ``.to_pandas()``."""

    def __init__(self, rows: Sequence[dict], columns: Sequence[str] = ()):
        self.rows = list(rows)
        names: list = list(columns)
        for r in self.rows:
            names.extend(k for k in r if k not in names)
        arrays = []
        for n in names:
            vals = [r.get(n) for r in self.rows]
            if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in vals) and any(v is not None for v in vals):
                arrays.append(np.array([np.nan if v is None else float(v) for v in vals], dtype=np.float64))
            elif all(isinstance(v, bool) for v in vals):
                arrays.append(np.array(vals, dtype=bool))
            else:
                arrays.append(np.array(vals, dtype=object))
        super().__init__(names, arrays)

    def __repr__(self) -> str:
        return f"<slosh.Table {len(self)} rows: {', '.join(self.columns)}>"


class _CaseDict(dict):
    """A case document read by :func:`load_case`: a dict that remembers its file's folder,
    against which its relative paths are resolved."""

    base: str = ""


def load_case(path: Union[str, os.PathLike]) -> dict:
    """The case file ``path`` as a dict to change and run: its relative paths (tables, the
    reference) stay relative to the file's folder when it is run."""
    with open(path, encoding="utf-8") as f:
        d = _CaseDict(json.load(f))
    d.base = os.path.dirname(os.path.abspath(path))
    return d


def _overrides(set: Union[None, Mapping[str, Any], Iterable[str]]) -> list:
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={v if isinstance(v, str) else json.dumps(v)}" for k, v in set.items()]
    if isinstance(set, str):
        return [set]
    return [str(s) for s in set]


def _case(case) -> tuple:
    """(path, document, base) of a case given as a path or a dict."""
    if isinstance(case, (str, os.PathLike)):
        return os.fspath(case), None, None
    if isinstance(case, Mapping):
        base = getattr(case, "base", "") or os.getcwd()
        return None, json.dumps(case), base
    raise TypeError(f"a case is a path or a dict, not {type(case).__name__}")


@contextlib.contextmanager
def _ctrl_c():
    """While a run works: the first Ctrl-C stops it after its step (its summary says
    ``interrupted``), a second raises KeyboardInterrupt at once, as ``slosh run`` does."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    count = [0]

    def handler(signum, frame):
        count[0] += 1
        if count[0] > 1:
            raise KeyboardInterrupt
        _slosh.interrupt()

    try:
        previous = signal.signal(signal.SIGINT, handler)
    except ValueError:  # pragma: no cover - not the main interpreter
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _columns(names, data) -> list:
    return [np.frombuffer(b, dtype=np.float64).copy() for b in data]


def run(
    case,
    set=None,
    out: Union[None, str, os.PathLike] = None,
    *,
    structure: Any = None,
    fluid: Any = None,
    overwrite: bool = False,
    force: bool = False,
    progress: bool = False,
) -> Record:
    """Runs ``case`` (a case file's path, or a dict as :func:`load_case` gives) and returns
    its :class:`Record`.

    ``set``: overrides as ``slosh run --set`` takes them, a dict ``{"coupling.dt": 0.001}``.
    ``out``: a folder to write the run's files into (``timeseries.csv``, ``summary.json``,
    the plots), as ``slosh run --out``; without it nothing is written to disk.
    ``structure``, ``fluid``: objects written in Python for those slots (docs/python.md,
    "Components written in Python"), replacing what the case puts there.

    Raises ValueError for a case that cannot run (with the program's message),
    :class:`RunFailed` for a run that failed after its first step, :class:`Interrupted` for
    one stopped by Ctrl-C.
    """
    path, document, base = _case(case)
    with _ctrl_c():
        r = _slosh.run(
            path, document, base, _overrides(set), None if out is None else os.fspath(out),
            overwrite, force, progress, structure, fluid,
        )
    summary = json.loads(r["summary"])
    coupling = None
    if "coupling_columns" in r:
        coupling = _Columns(r["coupling_columns"], _columns(r["coupling_columns"], r["coupling_data"]))
    rec = Record(r["columns"], _columns(r["columns"], r["data"]), summary, coupling, r["out"])
    if "failure" in r:
        raise RunFailed(r["failure"], rec) from r.get("python_error")
    if r["interrupted"]:
        raise Interrupted(f"interrupted at t = {summary.get('end_time_s')} s", rec) from r.get("python_error")
    return rec


def check(case, set=None, *, force: bool = False) -> dict:
    """Checks ``case`` as ``slosh check`` does, without running it: the cost against the
    limits (``force`` accepts one beyond the soft limits), the tables, the components and
    their connections, the reference. Returns the check as a dict (``ok``, ``estimate``
    with ``wall_time_s`` and ``peak_memory_mb``...); raises ValueError with the program's
    message for a case that would be refused."""
    path, document, base = _case(case)
    return json.loads(_slosh.check(path, document, base, _overrides(set), force))


def mass_motion(case, set=None):
    """The mass motion of the case's ``spheric_roll`` structure as the built-in roll model
    follows it: ``.at(t)`` gives ``(xi, xi_dot, xi_ddot)`` [m, m/s, m/s2] (for a roll model
    written in Python)."""
    path, document, base = _case(case)
    return _slosh.mass_motion(path, document, base, _overrides(set))


def _values(values) -> list:
    return [v if isinstance(v, str) else json.dumps(v) for v in values]


def stability(
    case,
    param: str,
    values: Sequence[Any],
    set=None,
    out=None,
    *,
    growth_tol: float = 0.5,
    windows: int = 10,
    end_time: Optional[float] = None,
) -> Table:
    """``slosh stability``: one run per value of ``param`` (``inertia_scale``, ``ratio``,
    ``dt``, ``omega``, ``scheme``, ``predictor``, ``accelerator`` or
    ``structure.<parameter>``), each judged stable or not from the growth of its envelopes.
    Returns the table of ``stability.csv`` (``value``, ``stable``, ``growth_rate_1_s``...).
    ``out``: the folder for ``stability.csv`` and ``stability.png``; without it they go to
    a temporary folder, removed afterwards."""
    path, document, base = _case(case)
    rows = _slosh.stability(
        path, document, base, _overrides(set), param, [str(v) for v in values],
        None if out is None else os.fspath(out), growth_tol, windows, end_time,
    )
    return Table(json.loads(rows), _STABILITY_COLUMNS)


_STABILITY_COLUMNS = (
    "value", "x", "stable", "growth_rate_1_s", "growth_phi_1_s", "growth_phi_ddot_1_s", "mean_iterations",
    "max_iterations", "nonconverged_steps", "steps", "work_difference_j", "error",
)
_SWEEP_COLUMNS = (
    "value", "status", "max_abs_phi_deg_0_20", "max_abs_phi_deg_0_30", "max_abs_phi_deg_all", "rms_vs_measured_deg",
    "mean_iterations", "interface_work_difference_j", "particles", "end_time_s", "wall_time_s", "error", "dir",
)


def sweep(case, param: str, values: Sequence[Any], set=None, out=None, *, progress: bool = False) -> Table:
    """``slosh sweep``: one run per value of the case key ``param`` (as for ``set``:
    ``structure.params.K_df``, ``coupling.dt``...). Returns the table of ``sweep.csv``
    (``value``, ``status``, the maxima of |phi|, the RMS difference from the measured roll,
    ``mean_iterations``...). ``out``: the folder of the points' runs and the tables; without
    it they go to a temporary folder, removed afterwards. A point that fails raises
    ValueError naming it (with ``out``, the others' figures are kept there)."""
    path, document, base = _case(case)
    rows = _slosh.sweep(
        path, document, base, _overrides(set), param, _values(values),
        None if out is None else os.fspath(out), progress,
    )
    return Table(json.loads(rows), _SWEEP_COLUMNS)


def validate(
    models: Sequence[str] = ("linear", "sw"),
    liquids: Sequence[str] = ("water", "oil", "glycerin"),
    *,
    out=None,
    merge=None,
    sph: str = "stored",
    drive: str = "estimated",
    calibrate: bool = False,
    rig_from=None,
    cases="cases",
    jobs: int = 2,
    verbose: bool = False,
    program=None,
    name: str = "spheric9",
) -> dict:
    """``slosh validate spheric9``: the validation with uncertainties (ASME V&V 20) of each
    liquid model against the benchmark's record. Returns the merged study (the content of
    ``validation.json``) as a dict whose ``rows`` (the verdicts), ``outcomes`` (every
    sample) and ``energy`` are :class:`Table` s.

    The samples run as ``slosh run`` processes, ``jobs`` at a time, of the ``slosh``
    program: ``program``, else ``$SLOSH_BIN``, else ``slosh`` on the PATH (``cargo build
    --release`` makes ``target/release/slosh``). ``merge``: merge an earlier study's folder
    instead. ``out``: the study's folder; without it a temporary one, removed afterwards.
    ``cases``: the ``cases/`` folder (relative to the current folder)."""
    import shutil
    import tempfile

    if name != "spheric9":
        raise ValueError(f"unknown benchmark `{name}` (known: spheric9)")
    exe = program or os.environ.get("SLOSH_BIN") or shutil.which("slosh")
    if merge is None and not exe:
        raise ValueError(
            "slosh.validate runs its samples with the `slosh` program: pass program=PATH "
            "(cargo build --release makes target/release/slosh) or set SLOSH_BIN"
        )
    tmp = tempfile.TemporaryDirectory(prefix="slosh-validate-") if out is None and merge is None else None
    folder = tmp.name if tmp is not None else os.fspath(out if out is not None else merge)
    saved = os.environ.get("SLOSH_PROGRAM")
    try:
        if exe:
            os.environ["SLOSH_PROGRAM"] = os.fspath(exe)
        text = _slosh.validate(
            list(models), list(liquids), jobs, folder, None if merge is None else os.fspath(merge),
            sph, drive, calibrate, None if rig_from is None else os.fspath(rig_from), os.fspath(cases), verbose,
        )
    finally:
        if saved is None:
            os.environ.pop("SLOSH_PROGRAM", None)
        else:
            os.environ["SLOSH_PROGRAM"] = saved
        if tmp is not None:
            tmp.cleanup()
    report = json.loads(text)
    for key in ("rows", "outcomes", "energy"):
        if isinstance(report.get(key), list):
            report[key] = Table(report[key])
    return report
