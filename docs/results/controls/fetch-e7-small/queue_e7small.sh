#!/usr/bin/env bash
# Fetch e7 regime (7 expert demonstrations in the learner) with the smaller recipe network
# ([256, 256] LayerNorm, batch 256): bc-only, constant, visual-sparse on seeds 0-2.
cd /work/main
while kill -0 $(cat /tmp/bg/reacher.pid) 2>/dev/null; do sleep 20; done
export DEMOS=studies/fetch-e10/demos/fetch-reach-close-train.h5
CLF=studies/fetch-e10/classifiers/fetch-reach-close-tcnn.pt
NET=("policy_kwargs={net_arch: [256, 256], layer_norm: true}" batch_size=256)
for seed in 0 1 2; do
  out=studies/screen/fetch-reach-close/e7-small-bc/seed$seed
  if [ ! -f $out/eval.json ]; then
    rm -rf $out
    MUJOCO_GL=egl .venv/bin/visreward train --task fetch-reach-close --algo sac --engine sbx --control bc-only \
      --demo-ratio 0.5 --demos $DEMOS --demo-kinds expert --demo-episodes 7 --seed $seed \
      --eval-episodes 10 --out $out --quiet "${NET[@]}" > /dev/null 2>&1 || echo "FAIL $out"
    MUJOCO_GL=egl .venv/bin/visreward evaluate $out --episodes 100 --quiet > /dev/null 2>&1
    python3 -c "import json;e=json.load(open('$out/eval.json'));print('e7-small-bc seed$seed', e['success_rate'])"
  fi
done
for seed in 0 1 2; do
  bash studies/screen/lever.sh e7-small-vs $seed visual-sparse --classifier $CLF --demo-kinds expert --demo-episodes 7 "${NET[@]}"
done
bash studies/screen/lever.sh e7-small-constant 0 constant --demo-kinds expert --demo-episodes 7 "${NET[@]}"
