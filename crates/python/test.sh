#!/usr/bin/env bash
# Builds the Python package into a fresh virtual environment and runs its tests:
# pip install ./crates/python (maturin builds the extension), then pytest.
# Usage: crates/python/test.sh [VENV_DIR]   (default: a temporary directory)
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=${1:-$(mktemp -d)/venv}
python3 -m venv "$venv"
"$venv/bin/pip" install -q --upgrade pip
"$venv/bin/pip" install -q numpy pytest
"$venv/bin/pip" install -q "./crates/python[dask]"
# The command line, for the test that renders one file from both front ends.
cargo build --release -q -p bundletrace
"$venv/bin/python" -m pytest -q crates/python/tests
