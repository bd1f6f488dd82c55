#!/usr/bin/env bash
# Issue 33, Deliver 2: the T-CNN through Pusher's paper camera and through pusher-close, on
# the same episodes (the paper's data: 10 expert training episodes, seeds 0-9; 10 held-out
# test episodes, seeds 1 000 000-1 000 009), then with the robot studies' negatives (40
# expert, 10 random, 10 wander, 40 noisy-expert training episodes; 3 epochs, as the robot
# studies train; then 6 epochs), each scored on the test episodes and on 10 fresh ones
# (seeds 2 000 000-2 000 009, recorded after the epochs were chosen). Scores go beside each
# checkpoint (TASK-tcnn.json) and into TASK-tcnn-test2.json; the table in
# docs/results/pusher.md is read from them.
set -eu
cd "$(dirname "$0")/../../.."
out=${OUT:-studies/pusher-views}
mkdir -p $out
for task in pusher pusher-close; do
  d=$out/$task
  mkdir -p $d
  [ -f $d/train10.h5 ] || .venv/bin/visreward demos collect --task $task --episodes 10 --seed 0 --workers 2 --out $d/train10.h5
  [ -f $d/test.h5 ] || .venv/bin/visreward demos collect --task $task --episodes 10 --seed 1000000 --workers 2 --out $d/test.h5
  [ -f $d/paper/$task-tcnn.pt ] || .venv/bin/visreward classifier train --task $task --arch tcnn --train $d/train10.h5 --test $d/test.h5 --out $d/paper/$task-tcnn.pt
done
for task in ${RICH_TASKS:-pusher-close}; do
  d=$out/$task
  [ -f $d/train-rich.h5 ] || .venv/bin/visreward demos collect --task $task --episodes 40 --seed 0 --random 10 --wander 10 --noisy 40 --workers 2 --out $d/train-rich.h5
  [ -f $d/rich/$task-tcnn.pt ] || .venv/bin/visreward classifier train --task $task --arch tcnn --train $d/train-rich.h5 --test $d/test.h5 --out $d/rich/$task-tcnn.pt epochs=3
  [ -f $d/rich6/$task-tcnn.pt ] || .venv/bin/visreward classifier train --task $task --arch tcnn --train $d/train-rich.h5 --test $d/test.h5 --out $d/rich6/$task-tcnn.pt epochs=6
  [ -f $d/test2.h5 ] || .venv/bin/visreward demos collect --task $task --episodes 10 --seed 2000000 --workers 2 --out $d/test2.h5
  for v in rich rich6; do
    .venv/bin/visreward classifier evaluate --demos $d/test2.h5 $d/$v/$task-tcnn.pt > $d/$v/$task-tcnn-test2.json
  done
done
