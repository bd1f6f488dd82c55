#!/usr/bin/env bash
# Issue 33, session 34: H at 3 updates per step (robot-pusher-v2's recipe, as
# ../pusher-utd/utd3.yaml gives it) with the visual dense reward of classifier CLF, on the
# pusher-utd3 study folder's demonstrations (its 200 one-corner expert episodes), 100k steps,
# on one core, then scored on the 100 test episodes (seeds 3 000 000 on). Usage:
#   run.sh NAME SEED CORE CLF     (the run in studies/pusher-clf/NAME)
set -eu
cd "$(dirname "$0")/../../.."
name=$1 seed=$2 core=$3 clf=$4
out=studies/pusher-clf/$name
taskset -c "$core" .venv/bin/visreward train --task pusher-close --algo sac --engine sbx \
  --reward visual-dense --classifier "$clf" --seed "$seed" --steps 100000 \
  --demos studies/pusher-utd3/demos/pusher-close-train.h5 --demo-ratio 0.5 --demo-kinds expert \
  --eval-every 25000 --eval-episodes 20 --checkpoint-every 10000 --threads 1 --out "$out" \
  'policy_kwargs={net_arch: [256, 256], layer_norm: true}' bc_weight=5 bc_qfilter=false \
  bc_pretrain_steps=100000 learning_starts=0 ent_coef=0.001 demo_start_share=0.75 \
  demo_start_latest=40 gradient_steps=3 > "$out.log" 2>&1
taskset -c "$core" .venv/bin/visreward evaluate --episodes 100 --quiet "$out" > "$out.eval" 2>&1
