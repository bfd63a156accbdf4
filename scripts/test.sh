#!/usr/bin/env bash
# Sets up the environment, checks the code with ruff (pyflakes, import order) and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m ruff check dembody tests benchmarks
.venv/bin/python -m pytest -q "$@"
