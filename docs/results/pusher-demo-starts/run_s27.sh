#!/usr/bin/env bash
# Issue 33, session 27: F's recipe (session 26) beside its controls and with the visual
# rewards, each trained on one core (taskset) and scored on 100 test episodes. The
# classifier and the pusher-close demonstrations first (the same seeds as the pusher ones:
# their actions and states are identical, only the camera differs), then the arms. Run
# folders go under $OUT (default studies/s27); keep their result files with
# scripts/keep_results.sh.
set -eu
cd "$(dirname "$0")/../../.."
out=${OUT:-studies/s27}
V=.venv/bin/visreward
D=studies/pcrit/pusher-train.h5            # 200 pusher expert demonstrations, seeds 0-199
C=$out/close
mkdir -p $C
[ -f $D ] || $V demos collect --task pusher --episodes 200 --workers 2 --out $D
[ -f $C/train-rich.h5 ] || $V demos collect --task pusher-close --episodes 40 --seed 0 \
  --random 10 --wander 10 --noisy 40 --workers 1 --out $C/train-rich.h5
[ -f $C/test.h5 ] || $V demos collect --task pusher-close --episodes 10 --seed 1000000 \
  --workers 1 --out $C/test.h5
[ -f $C/rich6/pusher-close-tcnn.pt ] || $V classifier train --task pusher-close --arch tcnn \
  --train $C/train-rich.h5 --test $C/test.h5 --out $C/rich6/pusher-close-tcnn.pt epochs=6
[ -f $C/learner200.h5 ] || $V demos collect --task pusher-close --episodes 200 --seed 0 \
  --workers 1 --out $C/learner200.h5
recipe="--clone-steps 100000 --no-qfilter --set ent_coef=0.001 --set demo_start_share=0.75
  --set demo_start_latest=40"
oracle() {  # oracle / control arms on pusher: NAME SEED ARGS...
  local name=$1 seed=$2; shift 2
  .venv/bin/python experiments/pusher_critic.py --demos $D $recipe --seed $seed "$@" \
    --out $out/$name
  $V evaluate --episodes 100 --quiet $out/$name
}
visual() {  # visual arms on pusher-close: NAME SEED REWARD ARGS...
  local name=$1 seed=$2 reward=$3; shift 3
  .venv/bin/python experiments/pusher_critic.py --task pusher-close --demos $C/learner200.h5 \
    --classifier $C/rich6/pusher-close-tcnn.pt $recipe --reward $reward --seed $seed "$@" \
    --steps 100000 --every 20000 --out $out/$name
  $V evaluate --episodes 100 --quiet $out/$name
}
oracle f-constant-seed1 1 --steps 100000 --every 20000 --reward constant
oracle bc-only-seed0 0 --steps 0 --reward constant --control bc-only
oracle bc-only-seed1 1 --steps 0 --reward constant --control bc-only
oracle fade800-dense 0 --steps 100000 --every 20000 --set demo_start_fade=800
visual f-visual-dense 0 visual-dense
visual f-visual-sparse 0 visual-sparse
visual f-visual-dense-seed1 1 visual-dense
oracle f-sparse 0 --steps 100000 --every 20000 --reward sparse
oracle f-constant-seed2 2 --steps 100000 --every 20000 --reward constant
visual f-visual-dense-seed2 2 visual-dense
