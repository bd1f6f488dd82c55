#!/usr/bin/env bash
# issue 34's profiles, 3000 steps each, pinned to core 1 while another run trains on core 0
cd /work/main
while kill -0 $(cat studies/speed-ab/ab.pid) 2>/dev/null; do sleep 10; done
export MUJOCO_GL=egl
P="taskset -c 1 .venv/bin/python benchmarks/profile_run.py --steps 3000"
CLF=studies/fetch-e10/classifiers/fetch-reach-close-tcnn.pt
D=studies/fetch-e10/demos/fetch-reach-close-train.h5
O=studies/profiles
$P --classifier $CLF --demos $D --demo-ratio 0.5 --json $O/demos-new.json "policy_kwargs={net_arch: [256, 256], layer_norm: true}" batch_size=256 > $O/demos-new.txt 2>&1
$P --classifier $CLF --demos $D --demo-ratio 0.5 --json $O/demos-old.json "policy_kwargs={net_arch: [400, 300], layer_norm: true}" batch_size=512 > $O/demos-old.txt 2>&1
$P --classifier $CLF --json $O/visual-nodemos.json > $O/visual-nodemos.txt 2>&1
$P --task fetch-reach --reward dense --json $O/oracle.json > $O/oracle.txt 2>&1
