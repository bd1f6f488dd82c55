#!/usr/bin/env bash
# Set up visreward on a fresh machine: Debian packages for headless rendering and Chromium
# for the labelling-page test (when missing), a virtual environment in .venv, and the
# package with its extras.
# Idempotent: a second run only checks. Serves both README commands.
set -euo pipefail
cd "$(dirname "$0")/.."

DEBS=(libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1 libosmesa6 chromium)
missing=()
for p in "${DEBS[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages (headless rendering; chromium for the labelling-page test): ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null 2>&1 || PY=python3
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $($PY --version)"
  "$PY" -m venv .venv
fi
stamp=.venv/.visreward-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "setup: installing visreward and its dependencies into .venv"
  .venv/bin/python -m pip install -q --upgrade pip 2>&1 | grep -v '^WARNING: Location' || true
  # torch is pinned (2.13.0 CPU build); an unpinned torch would pull a multi-GB CUDA build.
  .venv/bin/python -m pip install -q -e ".[dev,ray,sbx]" 2>&1 | grep -v '^WARNING: Location' || true
  .venv/bin/python -c "import visreward, torch, mujoco, gymnasium_robotics, sbx, optuna" \
    || { echo "setup: installation failed" >&2; exit 1; }
  touch "$stamp"
fi
echo "setup: ready (.venv/bin/visreward)"
