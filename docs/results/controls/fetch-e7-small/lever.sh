#!/usr/bin/env bash
# one recipe A/B run: lever.sh NAME SEED REWARD [extra train args...]; 100 test episodes
set -u
cd /work/main
name=$1 seed=$2 reward=$3; shift 3
task=${TASK:-fetch-reach-close}
out=studies/screen/$task/lever-$name/seed$seed
[ -f $out/eval.json ] && exit 0
rm -rf $out; mkdir -p $(dirname $out)
MUJOCO_GL=egl .venv/bin/visreward train --task $task --algo sac --engine sbx --reward $reward \
  --demo-ratio ${RATIO:-0.5} --demos ${DEMOS} --seed $seed --steps ${STEPS:-10000} \
  --eval-every 1000 --eval-episodes 10 --checkpoint-every 5000 --out $out --quiet "$@" > $out.log 2>&1 \
  || { echo "FAIL $out"; tail -3 $out.log; exit 1; }
MUJOCO_GL=egl .venv/bin/visreward evaluate $out --episodes 100 --quiet > /dev/null 2>&1
python3 - <<PY
import csv, json
e = json.load(open("$out/eval.json")); t = json.load(open("$out/train.json"))
c = [f"{float(r['success_rate']):.1f}" for r in csv.DictReader(open("$out/curve.csv"))]
print("$task lever-$name seed$seed", e["success_rate"], "curve", " ".join(c), "steps/s", t["steps_per_s"])
PY
