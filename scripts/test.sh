#!/usr/bin/env bash
# The test command: lint (ruff), type check (mypy), then the test suite (pytest).
# Slow checks are marked and deselected here; run them with: bash scripts/test.sh -m slow
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl}
echo "== ruff"; .venv/bin/ruff check src tests benchmarks experiments
echo "== mypy"; .venv/bin/mypy
echo "== pytest"; .venv/bin/python -m pytest -q --durations=25 "$@"
