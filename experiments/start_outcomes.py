"""Issue 33: what a run's training episodes reached, by where they started.

A run with demonstration starts (``demo_start_share``) begins some training episodes at a
demonstration's step k and lasts the 100 - k steps left. This script reads the run's last
checkpoint buffer, cuts it into episodes at their time limits, and reports per start bucket
and per part of the run the episodes' count, their success (the task's rule: the mean
measure over their last 10 steps under the threshold) and their final measure. The measure
is read from the observation (Pusher-v5: the object's and the goal's positions are its
last six entries).

    .venv/bin/python experiments/start_outcomes.py RUN [RUN ...] [--parts 3]
"""

from __future__ import annotations

import argparse
import pickle
from pathlib import Path

import numpy as np

BUCKETS = ((0, 0), (1, 30), (31, 60), (61, 90), (91, 99))


def episodes(run: Path) -> list[tuple[int, np.ndarray]]:
    """``(start step, D_P after each step)`` of every finished training episode."""
    from visreward.agents.checkpoints import checkpoints

    with open(checkpoints(run / "checkpoints")[0].buffer, "rb") as f:
        rb = pickle.load(f)
    n = rb.buffer_size if rb.full else rb.pos
    nxt = rb.next_observations[:n, 0]
    measure = np.linalg.norm(nxt[:, -6:-4] - nxt[:, -3:-1], axis=1)
    ends = np.flatnonzero((rb.timeouts[:n, 0] > 0) | (rb.dones[:n, 0] > 0))
    out, first = [], 0
    for end in ends:
        out.append((100 - (end + 1 - first), measure[first:end + 1]))
        first = end + 1
    return out


def report(run: Path, parts: int, threshold: float) -> None:
    eps = episodes(run)
    print(f"## {run} ({len(eps)} training episodes)\n")
    print("| part | start steps | episodes | success | final D_P [m] (median) |")
    print("|---|---|---|---|---|")
    for i, chunk in enumerate(np.array_split(np.arange(len(eps)), parts)):
        for lo, hi in BUCKETS:
            got = [eps[j] for j in chunk if lo <= eps[j][0] <= hi]
            if not got:
                continue
            succ = np.mean([m[-10:].mean() < threshold for _, m in got])
            final = np.median([m[-1] for _, m in got])
            print(f"| {i + 1}/{parts} | {lo}-{hi} | {len(got)} | {succ:.2f} | {final:.3f} |")
    print()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--parts", type=int, default=3, help="the run cut into this many parts")
    p.add_argument("--threshold", type=float, default=0.01)
    a = p.parse_args(argv)
    for run in a.runs:
        report(run, a.parts, a.threshold)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
