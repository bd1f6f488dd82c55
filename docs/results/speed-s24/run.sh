#!/usr/bin/env bash
# issue 34, session 24: the side-by-side benchmarks and the profiles, on the 2-core VM with
# nothing else running. C3 / S4: robot-fetch-close-v2's stage at bba8988 (T-CNN, 3 epochs) and
# now (tcnn-s4, 2 epochs), both trained on the same demonstrations D.
set -euo pipefail
cd "$(dirname "$0")/../../.."
export MUJOCO_GL=egl
D=studies/fv2/demos/fetch-reach-close-train.h5
C3=studies/fv2/tcnn3/fetch-reach-close-tcnn.pt
S4=studies/fv2/classifiers/fetch-reach-close-tcnn-s4.pt
O=docs/results/speed-s24
V=".venv/bin/python benchmarks/versus_commit.py --base bba8988 --steps 3000"
$V --recipe fetch-demos --base-classifier $C3 --classifier $S4 --demos $D > $O/versus-demos.txt 2>&1
$V --recipe fetch-oracle > $O/versus-oracle.txt 2>&1
# profiles: bba8988 (its src/ exported, imported first) on core 0 beside this checkout on core 1
BASE=$(mktemp -d); git archive bba8988 src | tar -x -C "$BASE"
P="benchmarks/profile_run.py --steps 3000"
PYTHONPATH=$BASE/src taskset -c 0 .venv/bin/python $P --classifier $C3 --demos $D --demo-ratio 0.5 --json $O/profile-demos-base.json > $O/profile-demos-base.txt 2>&1 &
taskset -c 1 .venv/bin/python $P --classifier $S4 --demos $D --demo-ratio 0.5 --json $O/profile-demos-now.json > $O/profile-demos-now.txt 2>&1
wait
PYTHONPATH=$BASE/src taskset -c 0 .venv/bin/python $P --task fetch-reach --reward dense --json $O/profile-oracle-base.json > $O/profile-oracle-base.txt 2>&1 &
taskset -c 1 .venv/bin/python $P --task fetch-reach --reward dense --json $O/profile-oracle-now.json > $O/profile-oracle-now.txt 2>&1
wait
rm -rf "$BASE"
