#!/usr/bin/env bash
# Copy a study's or a run's result files into docs/results/, never its checkpoints, replay
# buffers, models, classifier weights, demonstrations or logs:
#   bash scripts/keep_results.sh studies/NAME docs/results/controls/NAME
# Keeps the folder layout; refuses to write into a destination that already holds files.
set -euo pipefail
if [ $# -ne 2 ]; then echo "usage: $0 SRC DST" >&2; exit 2; fi
src=$1 dst=$2
[ -d "$src" ] || { echo "keep_results: $src is not a folder" >&2; exit 2; }
if [ -d "$dst" ] && [ -n "$(ls -A "$dst")" ]; then
  echo "keep_results: $dst already holds files; choose an empty or new folder" >&2; exit 2
fi
dst=$(mkdir -p "$dst" && cd "$dst" && pwd)
cd "$src"
find . -type f \( -name config.json -o -name curve.csv -o -name health.csv -o -name train.json \
  -o -name eval.json -o -name bc_pretrain.json -o -name critic_pretrain.json \
  -o -name critic_gap.json -o -name result.json -o -name report.md \
  -o -name results.csv -o -name study.json -o -name '*.png' -o -name '*.hash' \
  -o -path './classifiers/*.json' \) -not -path '*/checkpoints/*' -not -path '*/tb/*' -print0 |
  while IFS= read -r -d '' f; do mkdir -p "$dst/$(dirname "$f")" && cp "$f" "$dst/$f"; done
echo "keep_results: $(find "$dst" -type f | wc -l) files in $dst"
