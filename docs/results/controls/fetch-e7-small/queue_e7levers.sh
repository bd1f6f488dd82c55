#!/usr/bin/env bash
# after the profiles: e7-small levers on seed 0, core 1
cd /work/main
while pgrep -f run_profiles.sh > /dev/null; do sleep 10; done
export DEMOS=studies/fetch-e10/demos/fetch-reach-close-train.h5
CLF=studies/fetch-e10/classifiers/fetch-reach-close-tcnn.pt
NET=("policy_kwargs={net_arch: [256, 256], layer_norm: true}" batch_size=256)
RATIO=0.25 taskset -c 1 bash studies/screen/lever.sh e7-small-vs-r25 0 visual-sparse --classifier $CLF --demo-kinds expert --demo-episodes 7 "${NET[@]}"
STEPS=20000 taskset -c 1 bash studies/screen/lever.sh e7-small-vs-20k 0 visual-sparse --classifier $CLF --demo-kinds expert --demo-episodes 7 "${NET[@]}"
