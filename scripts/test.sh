#!/usr/bin/env bash
# The test command: lint (ruff), type check (mypy), then the test suite (pytest), spread
# over one pytest-xdist worker per core (the README replay's commands, which build on each
# other, run in one worker, in order; so do the tests that share the Ray cluster). Before a
# commit, the tier without the end-to-end replays (the docs' commands, the Ray cluster, the
# experiment scripts) is enough: bash scripts/test.sh -m "not slow and not e2e".
# Arguments replace the default selection. Slow checks are marked and deselected; run them
# with: bash scripts/test.sh -m slow
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl}
echo "== ruff"; .venv/bin/ruff check src tests benchmarks experiments
echo "== mypy"; .venv/bin/mypy
XDIST=(-n "${VISREWARD_TEST_WORKERS:-logical}" --dist loadgroup)
start=$SECONDS
echo "== pytest ${*:--m 'not slow'}"
.venv/bin/python -m pytest -q --durations=25 "${XDIST[@]}" "$@"
echo "== pytest: $((SECONDS - start)) s"
