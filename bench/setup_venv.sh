#!/usr/bin/env bash
# Makes bench/.venv with the Python packages the comparison scripts need (mitsuba, numpy).
set -euo pipefail
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install -q mitsuba numpy scipy pillow
echo "bench/.venv ready: run bench/.venv/bin/python bench/oracle_vs_mitsuba.py"
