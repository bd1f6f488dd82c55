"""Speed-up of the local backend from 1 to 2 workers on the same small grid.

    .venv/bin/python benchmarks/study_workers.py [--steps 3000] [--seeds 2] [--engine sbx]

Runs Pendulum x SAC x {dense, sparse} x seeds with 1 worker, then with 2, each in a fresh
folder, and prints the wall times and the ratio.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from visreward.study import parse_config, run_study


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--engine", default="sb3", help="sb3 or sbx (XLA threads per worker)")
    args = p.parse_args()
    walls = {}
    for workers in (1, 2):
        cfg = parse_config({
            "name": f"workers{workers}", "tasks": ["pendulum"], "algorithms": ["sac"],
            "rewards": ["dense", "sparse"], "seeds": list(range(args.seeds)),
            "steps": {"pendulum": args.steps}, "eval_episodes": 10,
            "curve_every": args.steps, "curve_episodes": 2, "checkpoint_every": args.steps,
            "classifiers": ["fast"], "reward_classifiers": ["fast"], "demos_train": 2,
            "demos_test": 2, "classifier_train": {"epochs": 1, "progress_bar": False},
            "workers": workers, "engine": args.engine})
        with tempfile.TemporaryDirectory() as tmp:
            run_study(cfg, Path(tmp) / "s")  # demos and classifier first (not timed)...
            for d in (Path(tmp) / "s" / "runs").iterdir():
                import shutil

                shutil.rmtree(d)
            t0 = time.perf_counter()
            run_study(cfg, Path(tmp) / "s")  # ...then the agents alone
            walls[workers] = time.perf_counter() - t0
    n = 2 * args.seeds
    print(f"\n{n} runs of {args.steps} SAC steps on {args.engine}: 1 worker {walls[1]:.1f} s, "
          f"2 workers {walls[2]:.1f} s, speed-up {walls[1] / walls[2]:.2f}x")


if __name__ == "__main__":
    main()
