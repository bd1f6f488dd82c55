#!/usr/bin/env bash
# The test command: lint (ruff), type check (mypy), then the test suite (pytest) in two
# tiers, each timed: the fast tier (every test but the end-to-end replays; run it alone
# before a commit with `bash scripts/test.sh -m "not slow and not e2e"`), then the
# end-to-end replays (marked e2e: the docs' commands, the Ray cluster, the experiment
# scripts). Arguments replace the tiers with one pytest run of their own. Slow checks are
# marked and deselected; run them with: bash scripts/test.sh -m slow
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl}
echo "== ruff"; .venv/bin/ruff check src tests benchmarks experiments
echo "== mypy"; .venv/bin/mypy
if [ "$#" -gt 0 ]; then
    echo "== pytest $*"; .venv/bin/python -m pytest -q --durations=25 "$@"
    exit
fi
for tier in "not slow and not e2e" "e2e and not slow"; do
    echo "== pytest -m \"$tier\""
    start=$SECONDS
    .venv/bin/python -m pytest -q --durations=25 -m "$tier"
    echo "== tier \"$tier\": $((SECONDS - start)) s"
done
