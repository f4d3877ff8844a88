"""docs/python.md runs as written: its Python blocks, one after the other in one namespace,
from the repository's root (figures drawn off screen)."""

import os
import re
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_the_walk_through_runs_as_written(monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    text = (ROOT / "docs" / "python.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    assert len(blocks) >= 5, "the walk-through's blocks"
    monkeypatch.chdir(ROOT)
    before = sorted(os.listdir(ROOT))
    ns = {"__name__": "__walkthrough__"}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*non-interactive.*")
        for k, b in enumerate(blocks):
            try:
                exec(compile(b, f"docs/python.md block {k + 1}", "exec"), ns)
            except Exception as e:  # pragma: no cover - the message names the block
                raise AssertionError(f"docs/python.md block {k + 1} failed: {e!r}") from e
    out = capsys.readouterr().out
    assert "refused:" in out and "largest difference:" in out
    assert float(out.split("largest difference:")[1].split()[0]) < 1e-9
    assert "UNSTABLE" in out and "stable" in out
    assert sorted(os.listdir(ROOT)) == before, "the walk-through writes nothing"
