#!/usr/bin/env bash
# Issue 33, session 29: F's recipe (docs/results/pusher.md, sessions 26-27) with the changes
# given as --set (bc_on_mean, ent_coef, gradient_steps), the visual dense reward through
# pusher-close and the session-27 classifier (or --reward constant, the control), 100k
# steps, each run on one core and scored on 100 test episodes. Inputs: run_s27.sh's (studies/s27/close and
# studies/pcrit/pusher-train.h5). Usage: run_s29.sh NAME SEED CORE REWARD [--set K=V ...]
# (--checkpoint-every N and, to continue a stopped run, --resume: the log is appended to.)
set -eu
cd "$(dirname "$0")/../../.."
out=${OUT:-studies/s29}
name=$1 seed=$2 core=$3 reward=$4; shift 4
C=studies/s27/close
clf=()  # a visual reward's classifier; an oracle reward or the control takes none
case $reward in visual-*) clf=(--classifier $C/rich6/pusher-close-tcnn.pt) ;; esac
mkdir -p $out
taskset -c $core .venv/bin/python experiments/pusher_critic.py --task pusher-close \
  --demos $C/learner200.h5 "${clf[@]}" \
  --clone-steps 100000 --no-qfilter --set ent_coef=0.001 --set demo_start_share=0.75 \
  --set demo_start_latest=40 --reward $reward --seed $seed --steps 100000 --every 25000 \
  "$@" --out $out/$name >> $out/$name.log 2>&1
taskset -c $core .venv/bin/visreward evaluate --episodes 100 --quiet $out/$name \
  > $out/$name.eval 2>&1
