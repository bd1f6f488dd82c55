#!/usr/bin/env bash
# issue 34, session 25: the recipe side by side against bba8988 once more, and the report's
# Wilcoxon benchmark, on the 2-core VM with nothing else running. D / C3 / S4 as in
# speed-s24/run.sh (robot-fetch-close-v2's demonstrations and its two classifiers).
set -euo pipefail
cd "$(dirname "$0")/../../.."
export MUJOCO_GL=egl
D=studies/fv2/demos/fetch-reach-close-train.h5
C3=studies/fv2/tcnn3/fetch-reach-close-tcnn.pt
S4=studies/fv2/classifiers/fetch-reach-close-tcnn-s4.pt
O=docs/results/speed-s25
.venv/bin/python benchmarks/versus_commit.py --base bba8988 --steps 3000 --recipe fetch-demos \
    --base-classifier $C3 --classifier $S4 --demos $D --repeat 2 > $O/versus-demos-repeat2.txt 2>&1
.venv/bin/python benchmarks/report_stats.py --n 6 9 12 13 --repeat 3 > $O/report-stats.txt 2>&1
