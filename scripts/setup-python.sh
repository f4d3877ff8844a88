#!/usr/bin/env bash
# Creates .venv with the Python packages the cross-checks need (fmpy, pythonfmu) and
# those the Python package is built and tested with (maturin, numpy, pytest, matplotlib, pandas).
# Idempotent: a venv that already has them is left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ -x .venv/bin/python ] && .venv/bin/python -c "import fmpy, pythonfmu, maturin, numpy, pytest, matplotlib, pandas" 2>/dev/null; then
  exit 0
fi
"$PY" -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r scripts/requirements.txt
.venv/bin/python -c "import fmpy, pythonfmu; print('python test environment ready: fmpy', fmpy.__version__)"
