#!/usr/bin/env bash
# Set up .venv on a fresh machine. The CPU build of PyTorch 2.13.0 is installed first, so
# that the project's torch range is already satisfied and pip never pulls a CUDA build.
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check "torch==2.13.0"
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".[test,fetch,mario,ray,bench]"
