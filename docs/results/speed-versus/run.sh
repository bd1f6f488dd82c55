#!/usr/bin/env bash
cd /work/main
while pgrep -f queue_e7small.sh > /dev/null; do sleep 5; done
export MUJOCO_GL=egl
CLF=studies/fetch-e10/classifiers/fetch-reach-close-tcnn.pt
D=studies/fetch-e10/demos/fetch-reach-close-train.h5
.venv/bin/python benchmarks/versus_commit.py --base bba8988 --recipe fetch-demos --classifier $CLF --demos $D --steps 3000 > studies/versus/fetch-demos.txt 2>&1
.venv/bin/python benchmarks/versus_commit.py --base bba8988 --recipe fetch-oracle --steps 3000 > studies/versus/fetch-oracle.txt 2>&1
