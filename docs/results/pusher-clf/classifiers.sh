#!/usr/bin/env bash
# Issue 33, session 34: the two classifiers of the pusher-clf A/B. "rich6" is session 27's
# recipe (run_s27.sh: 40 free-expert, 10 random, 10 wander and 40 noisy-expert episodes of
# pusher-close, the T-CNN at 6 epochs), which session 30's 64% run used; "study6" is the
# study's own data (the pusher-utd3 folder's training file: 200 one-corner expert, 10 random,
# 10 wander, 40 noisy-expert episodes) at 6 epochs instead of the study's 3.
set -eu
cd "$(dirname "$0")/../../.."
V=.venv/bin/visreward C=studies/pusher-clf D=studies/pusher-utd3/demos
mkdir -p $C
[ "${1:-both}" = study6 ] || [ -f $C/train-rich.h5 ] || $V demos collect --task pusher-close --episodes 40 --seed 0 \
  --random 10 --wander 10 --noisy 40 --workers 1 --out $C/train-rich.h5
case ${1:-both} in
  rich6|both) $V classifier train --task pusher-close --arch tcnn --train $C/train-rich.h5 \
    --test $D/pusher-close-test.h5 --out $C/rich6/pusher-close-tcnn.pt epochs=6 ;;&
  study6|both) $V classifier train --task pusher-close --arch tcnn --train $D/pusher-close-train.h5 \
    --test $D/pusher-close-test.h5 --out $C/study6/pusher-close-tcnn.pt epochs=6 ;;
esac
