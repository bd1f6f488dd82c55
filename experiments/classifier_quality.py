"""Classifier quality on the paper's default data (issue: success classifiers, point 6).

For each task: 10 training and 10 test expert demonstrations (disjoint seeds), every
architecture trained on the training demos and scored on the test demos; prints the
Table 2-style Markdown, the training time per architecture, and where the test errors lie:
how many of them are within one threshold of the task's success boundary (e.g. Pusher: a
frame with D_P in (0, 2 cm) counted on the wrong side of 1 cm), where the picture differs from
a frame across the boundary by a pixel or two.

    .venv/bin/python experiments/classifier_quality.py [--task T ...] [--arch A ...] \
        [--out studies/classifiers]

It runs the study's own demo and classifier stages, so a study pointed at the same folder
(e.g. ``visreward study run reduced --out studies/reduced``) reuses what it made.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from visreward.classifiers import SuccessClassifier
from visreward.demos.dataset import load_dataset
from visreward.io import read_json
from visreward.report.table2 import table2_markdown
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
    p.add_argument("--no-train", action="store_true",
                   help="score the checkpoints already in --out (no demo or training stage)")
    p.add_argument("--checkpoints", default=None,
                   help="with --no-train: a folder of TASK-ARCH.pt / TASK-ARCH.json files (as "
                        "`visreward classifier train --out DIR/TASK-ARCH.pt` writes) to score "
                        "on --out's test demos instead of --out's own classifiers")
    args = p.parse_args()
    tasks = args.task or ["pendulum", "reacher", "pusher", "fetch-reach"]
    archs = args.arch or ["cnn", "tcnn", "fast"]
    cfg = parse_config({"name": "classifiers", "tasks": tasks, "algorithms": ["sac"],
                        "rewards": ["dense"], "seeds": [0], "steps": dict.fromkeys(tasks, 1),
                        "classifiers": archs, "reward_classifiers": [archs[0]],
                        "demos_random": args.random, "demos_noisy": args.noisy})
    store = Store(Path(args.out))
    store.root.mkdir(parents=True, exist_ok=True)
    def ckpt(task: str, arch: str) -> Path:
        if args.checkpoints:
            return Path(args.checkpoints) / f"{task}-{arch}.pt"
        return store.classifier(task, arch)

    if args.no_train:
        table = {t: {a: read_json(ckpt(t, a).with_suffix(".json")) for a in archs}
                 for t in tasks}
    else:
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
    print()
    print("| task | arch | test errors | of them within 1 threshold of the boundary "
          "| test frames in that band |")
    print("|---|---|---|---|---|")
    from visreward.tasks import get_task

    for task in table:
        thr = get_task(task).threshold
        ds = load_dataset(store.demos(task, "test"))
        fs = ds.frame_set()
        near = np.abs(np.concatenate([e.measures for e in ds.episodes]) - thr) < thr
        for arch in table[task]:
            wrong = SuccessClassifier.load(ckpt(task, arch)).classify(fs.frames) != fs.success
            print(f"| {task} | {arch} | {wrong.sum()} | {(wrong & near).sum()} | {near.sum()} |")
    if not args.no_train:  # merged with the tasks of earlier runs
        path = store.root / "table2.json"
        merged = read_json(path) if path.exists() else {}
        merged.update(table)
        path.write_text(json.dumps(merged, indent=2, default=str))


if __name__ == "__main__":
    main()
