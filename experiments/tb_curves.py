"""One logged scalar of several runs side by side, from their TensorBoard logs.

    .venv/bin/python experiments/tb_curves.py rollout/ep_rew_mean RUN [RUN ...] [--every 10000]

SB3 logs each run's training scalars (``rollout/ep_rew_mean``: the mean training return of
the last 100 episodes; ``train/ent_coef``: SAC's entropy coefficient) in its
``tb/run_1/`` folder. For each mark (every ``--every`` steps up to ``--until``) this prints
the mean of each run's logged values within 2000 steps of it, or ``-`` where the run has
none (it stopped, or has not got there). Issue 33 (docs/results/pusher.md, session 29).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def series(run: Path, tag: str) -> dict[int, float]:
    """Step -> value of ``tag`` in the run's first TensorBoard log ({} when it has none)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    files = sorted((run / "tb" / "run_1").glob("events*"))
    if not files:
        return {}
    acc = EventAccumulator(str(files[0]))
    acc.Reload()
    if tag not in acc.Tags()["scalars"]:
        return {}
    return {e.step: e.value for e in acc.Scalars(tag)}


def near(values: dict[int, float], mark: int, window: int = 2000) -> str:
    hits = [v for k, v in values.items() if abs(k - mark) <= window]
    return f"{sum(hits) / len(hits):.4g}" if hits else "-"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("tag")
    p.add_argument("runs", type=Path, nargs="+")
    p.add_argument("--every", type=int, default=10000)
    p.add_argument("--until", type=int, default=100000)
    a = p.parse_args(argv)
    curves = [series(r, a.tag) for r in a.runs]
    print(f"{a.tag}, each run's mean within 2000 steps of the mark\n")
    print("| step | " + " | ".join(r.name for r in a.runs) + " |")
    print("|---|" + "---|" * len(a.runs))
    for mark in range(a.every, a.until + 1, a.every):
        print(f"| {mark} | " + " | ".join(near(c, mark) for c in curves) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
