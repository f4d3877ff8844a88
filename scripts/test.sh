#!/usr/bin/env bash
# The project's one test command: sets up what the tests need, then runs them all.
# Usage: scripts/test.sh [extra cargo test arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-python.sh
export SLOSH_PYTHON="$PWD/.venv/bin/python"
cargo test --workspace --locked "$@"
# The Python package (docs/python.md): `pip install .` of this tree into .venv, then its
# tests. The extension is built with Cargo's dev profile, which takes the dependencies
# `cargo test` has just built (optimised), rather than with a release build of its own;
# the tests compare runs with the `slosh` program that `cargo test` built.
target="${CARGO_TARGET_DIR:-$PWD/target}"
PATH="$PWD/.venv/bin:$PATH" MATURIN_PEP517_ARGS="--profile dev --locked" \
  .venv/bin/python -m pip install --quiet --no-build-isolation --no-deps --force-reinstall .
SLOSH_BIN="$target/debug/slosh" .venv/bin/python -m pytest python/tests
