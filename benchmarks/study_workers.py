"""Speed-up of the local backend from 1 to 2 workers on the same small grid.

    .venv/bin/python benchmarks/study_workers.py [--steps 3000] [--seeds 2] [--engine sbx]

Runs Pendulum x SAC x {dense, sparse} x seeds three ways, each in a fresh folder: 1 worker
with the threads the study gives it (all the cores), 1 worker pinned to 1 thread, and 2
workers (1 thread each). It prints the wall times, the speed-ups, and the most threads any
worker process held (sampled from /proc while it ran: JAX starts threads of its own beside
XLA's compute pool). Oversubscription shows as 2 workers gaining much less than 2x over the
1-thread single worker; a gain over the all-cores single worker that is smaller than that
is what the extra threads bought the single worker.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import threading
import time
from pathlib import Path

import visreward.study.runner as runner
from visreward.study import parse_config, run_study


def _worker_threads(stop: threading.Event, peak: list[int]) -> None:
    """Sample the thread counts of this process's children (the pool's workers)."""
    me = str(os.getpid())
    while not stop.is_set():
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
                if stat[1] == me:  # ppid
                    peak[0] = max(peak[0], len(os.listdir(f"/proc/{pid}/task")))
            except (OSError, IndexError):
                continue
        time.sleep(0.5)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--engine", default="sb3", help="sb3 or sbx (XLA threads per worker)")
    args = p.parse_args()
    walls, peaks = {}, {}
    default_threads = runner.threads_per_worker
    for name, workers, one_thread in (("1 worker", 1, False), ("1 worker, 1 thread", 1, True),
                                      ("2 workers", 2, False)):
        cfg = parse_config({
            "name": f"workers{workers}", "tasks": ["pendulum"], "algorithms": ["sac"],
            "rewards": ["dense", "sparse"], "seeds": list(range(args.seeds)),
            "steps": {"pendulum": args.steps}, "eval_episodes": 10,
            "curve_every": args.steps, "curve_episodes": 2, "checkpoint_every": args.steps,
            "classifiers": ["fast"], "reward_classifiers": ["fast"], "demos_train": 2,
            "demos_test": 2, "classifier_train": {"epochs": 1, "progress_bar": False},
            "workers": workers, "engine": args.engine})
        runner.threads_per_worker = (lambda w: 1) if one_thread else default_threads
        with tempfile.TemporaryDirectory() as tmp:
            run_study(cfg, Path(tmp) / "s")  # demos and classifier first (not timed)...
            for d in (Path(tmp) / "s" / "runs").iterdir():
                shutil.rmtree(d)
            stop, peak = threading.Event(), [0]
            sampler = threading.Thread(target=_worker_threads, args=(stop, peak), daemon=True)
            sampler.start()
            t0 = time.perf_counter()
            run_study(cfg, Path(tmp) / "s")  # ...then the agents alone
            walls[name] = time.perf_counter() - t0
            stop.set()
            sampler.join()
            peaks[name] = peak[0]
    runner.threads_per_worker = default_threads
    n = 2 * args.seeds
    print(f"\n{n} runs of {args.steps} SAC steps on {args.engine}, {os.cpu_count()} cores:")
    for name, wall in walls.items():
        print(f"  {name:<20} {wall:7.1f} s   (a worker held up to {peaks[name]} threads)")
    print(f"speed-up of 2 workers: {walls['1 worker'] / walls['2 workers']:.2f}x over 1 worker, "
          f"{walls['1 worker, 1 thread'] / walls['2 workers']:.2f}x over 1 worker on 1 thread")


if __name__ == "__main__":
    main()
