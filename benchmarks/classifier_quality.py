"""Classifier quality on the paper's default data (issue: success classifiers, point 6).

For each task: 10 training and 10 test expert demonstrations (disjoint seeds), every
architecture trained on the training demos and scored on the test demos; prints the
Table 2-style Markdown and the training time per architecture.

    .venv/bin/python benchmarks/classifier_quality.py [--task T ...] [--arch A ...] \
        [--out studies/classifiers]

It runs the study's own demo and classifier stages, so a study pointed at the same folder
(e.g. ``visreward study run reduced --out studies/reduced``) reuses what it made.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from visreward.classifiers import table2_markdown
from visreward.study.config import parse_config
from visreward.study.runner import stage_classifiers, stage_demos
from visreward.study.store import Store


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", action="append", default=None)
    p.add_argument("--arch", action="append", default=None)
    p.add_argument("--out", default="studies/classifiers")
    p.add_argument("--random", type=int, default=0,
                   help="random-action episodes added to the training demos (paper: 0)")
    p.add_argument("--noisy", type=int, default=0,
                   help="noisy-expert episodes added to the training demos (paper: 0)")
    args = p.parse_args()
    tasks = args.task or ["pendulum", "reacher", "pusher", "fetch-reach"]
    archs = args.arch or ["cnn", "tcnn", "fast"]
    cfg = parse_config({"name": "classifiers", "tasks": tasks, "algorithms": ["sac"],
                        "rewards": ["dense"], "seeds": [0], "steps": dict.fromkeys(tasks, 1),
                        "classifiers": archs, "reward_classifiers": [archs[0]],
                        "demos_random": args.random, "demos_noisy": args.noisy})
    store = Store(Path(args.out))
    store.root.mkdir(parents=True, exist_ok=True)
    stage_demos(cfg, store)
    table = stage_classifiers(cfg, store)
    print()
    print(table2_markdown(table))
    print("| task | arch | train s | Brier | ECE | progress MAE |")
    print("|---|---|---|---|---|---|")
    for task, by_arch in table.items():
        for arch, m in by_arch.items():
            print(f"| {task} | {arch} | {m.get('train_s', float('nan'))} | {m['brier']:.3f} | "
                  f"{m['ece']:.3f} | {m.get('progress_mae', float('nan')):.3f} |")
    (store.root / "table2.json").write_text(json.dumps(table, indent=2, default=str))


if __name__ == "__main__":
    main()
