#!/usr/bin/env bash
# A/B of the Fetch demonstration recipe's network: [256, 256] batch 256 against the packaged
# [400, 300] batch 512 (F_init of session 18: 99/96/100% on seeds 0-2).
set -e
V=/work/main/.venv/bin
export MUJOCO_GL=egl
[ -f fetch_d40.h5 ] || $V/visreward demos collect --task fetch-reach --episodes 40 --slow 10 --out fetch_d40.h5
for S in "$@"; do
  N=F_small_s$S
  [ -f $N/eval.json ] && continue
  $V/visreward train --task fetch-reach --algo sac --reward sparse --engine sbx \
    --demos fetch_d40.h5 --demo-kinds expert,slow-expert --demo-ratio 0.5 \
    --steps 10000 --eval-every 1000 --eval-episodes 10 --out $N --quiet \
    "policy_kwargs={net_arch: [256, 256], layer_norm: true}" batch_size=256 \
    bc_weight=5 bc_pretrain_steps=2000 learning_starts=0 --seed $S
  $V/visreward evaluate $N --episodes 100
done
