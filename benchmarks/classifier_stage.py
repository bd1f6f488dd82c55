"""A study's classifier stage, timed: its demonstrations (train and test sets, as the study
records them) and each classifier arm's training, with its Table 2 scores on the test set.

    .venv/bin/python benchmarks/classifier_stage.py --preset robot-fetch-close-v2 \\
        --workers 1 --workers 2 --arm tcnn --arm tcnn:batch_size=64 --json stage.json

``--workers`` (repeatable) records the demonstrations once per value, side by side in this
run, and checks that every value gives the same data (its fingerprint). Each ``--arm``
``ARCH[:KEY=VALUE,...]`` trains ``ARCH`` on the recorded training set with the preset's
``classifier_train`` settings, KEY=VALUE replacing single ones (any ``TrainConfig`` field;
values are YAML), and is scored on the test set as the study scores it. The table gives
each arm's seconds and scores, and each score's difference from the first arm's.
``--demos DIR`` keeps the demonstrations there and reuses them on the next call (then no
recording is timed).

``--base COMMIT`` first runs the whole stage (recording on one process, then each
``--base-arm``, default ``tcnn``) with that commit's ``src/`` (``git archive``, imported
ahead of the installed package, as ``versus_commit.py`` does) in a subprocess, then this
checkout's, and prints the stage's seconds on each side and their ratio:

    .venv/bin/python benchmarks/classifier_stage.py --base bba8988 --workers 2 \
        --arm tcnn-s4:precise_bn_frames=2048
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

METRICS = ("accuracy", "precision", "recall", "f1", "roc_auc")


def record(preset: str, workers: list[int], folder: Path) -> dict[str, Any]:
    """Record the preset's train and test demonstrations once per ``workers`` value (the
    last recording is kept in ``folder``); seconds per value and the data's fingerprints."""
    from visreward.demos.collect import collect
    from visreward.demos.dataset import save_dataset
    from visreward.study.config import load_config
    from visreward.study.runner import _demo_plan
    from visreward.tasks import get_task

    cfg = load_config(preset)
    (task,) = cfg.tasks
    out: dict[str, Any] = {"task": task, "record_s": {}, "fingerprints": {}}
    for w in workers:
        t0, prints = time.perf_counter(), []
        for split, n, seed, extra, _digest in _demo_plan(cfg, task):
            if w > 1:  # a base commit's collect may have no workers
                extra = {**extra, "workers": w}
            ds = collect(get_task(task), n, seed, progress=False, **extra)
            save_dataset(ds, folder / f"{split}.h5")
            prints.append(ds.fingerprint())
        out["record_s"][w] = round(time.perf_counter() - t0, 1)
        out["fingerprints"][w] = prints
    return out


def parse_arm(text: str) -> tuple[str, dict[str, Any]]:
    arch, _, rest = text.partition(":")
    options = {}
    for pair in filter(None, rest.split(",")):
        key, sep, value = pair.partition("=")
        if not sep:
            raise SystemExit(f"--arm option {pair!r} is not KEY=VALUE")
        options[key] = yaml.safe_load(value)
    return arch, options


def train_arm(preset: str, arm: str, folder: Path) -> dict[str, Any]:
    """Train and score one arm as the study's classifier stage does."""
    from visreward.classifiers.train import train_and_score
    from visreward.demos.dataset import load_dataset
    from visreward.study.config import load_config

    arch, options = parse_arm(arm)
    cfg = load_config(preset)
    train, test = load_dataset(folder / "train.h5"), load_dataset(folder / "test.h5")
    t0 = time.perf_counter()
    metrics = train_and_score(train, test, arch, folder / f"{arm}.pt", folder / f"{arm}.json",
                              folder / "train.h5",
                              **{**cfg.classifier_train, "progress_bar": False, **options})
    return {"arm": arm, "seconds": round(time.perf_counter() - t0, 1),
            **{k: metrics[k] for k in METRICS}}


def stage_seconds(out: dict[str, Any]) -> float:
    """The stage's seconds: its (last) recording and every arm's training and scoring."""
    return float(list(out["record_s"].values())[-1] + sum(r["seconds"] for r in out["arms"]))


def versus_base(args: argparse.Namespace) -> None:
    """The base commit's stage in a subprocess, then this checkout's (see the docstring)."""
    import os
    import subprocess
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from versus_commit import export_src

    with tempfile.TemporaryDirectory() as tmp:
        src = export_src(args.base, Path(tmp))
        sides = {}
        for side, env_src, workers, arms in (
                ("base", str(src), [1], args.base_arm or ["tcnn"]),
                ("this", None, args.workers or [1], args.arm or ["tcnn"])):
            env = {**os.environ, **({"PYTHONPATH": env_src} if env_src else {})}
            cmd = [sys.executable, __file__, "--preset", args.preset,
                   "--json", f"{tmp}/{side}.json", "--demos", f"{tmp}/{side}"]
            cmd += [f"--workers={w}" for w in workers[-1:]] + [f"--arm={a}" for a in arms]
            subprocess.run(cmd, check=True, env=env)
            sides[side] = json.loads(Path(f"{tmp}/{side}.json").read_text())
    base, this = stage_seconds(sides["base"]), stage_seconds(sides["this"])
    print(f"stage at {args.base}: {base:.1f} s; here: {this:.1f} s; speed-up {base / this:.2f}x")
    if args.json:
        args.json.write_text(json.dumps({"base": args.base, "sides": sides,
                                         "speed_up": base / this}, indent=2))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", default=None)
    ap.add_argument("--base-arm", action="append", default=None)
    ap.add_argument("--preset", default="robot-fetch-close-v2")
    ap.add_argument("--workers", type=int, action="append", default=None)
    ap.add_argument("--arm", action="append", default=None)
    ap.add_argument("--demos", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    if args.base:
        versus_base(args)
        return
    arms = args.arm or ["tcnn"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.demos or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        out: dict[str, Any] = {"preset": args.preset}
        if not (folder / "train.h5").exists() or args.workers:
            out.update(record(args.preset, args.workers or [1], folder))
            for w, s in out["record_s"].items():
                print(f"demonstrations, {w} worker(s): {s:.1f} s")
            if len({tuple(p) for p in out["fingerprints"].values()}) != 1:
                raise SystemExit("the recordings differ between worker counts")
        rows = [train_arm(args.preset, arm, folder) for arm in arms]
    out["arms"] = rows
    print(f"{'arm':40s} {'s':>7s} " + " ".join(f"{m:>9s}" for m in METRICS))
    for r in rows:
        print(f"{r['arm']:40s} {r['seconds']:7.1f} "
              + " ".join(f"{r[m]:9.4f}" for m in METRICS))
        if r is not rows[0]:
            print(f"{'  vs ' + rows[0]['arm'] + ' (speed-up)':40s} "
                  f"{rows[0]['seconds'] / r['seconds']:6.2f}x "
                  + " ".join(f"{r[m] - rows[0][m]:+9.4f}" for m in METRICS))
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
