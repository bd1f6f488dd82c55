"""Issue 33: Pusher demonstrations of an expert that always pushes with the same corner.

The registered expert chooses, per episode, which inner corner of the wrist pushes (by its
IK cost), and the choice is half +1 and half -1, interleaved over the push directions
(docs/results/pusher.md, session 26): for nearby start states the demonstrations travel to
two different poses, and a clone of them (a Gaussian policy's mean) averages the two. This
records ``--episodes`` expert episodes of ``pusher`` (seeds from ``--seed``) with
``PusherExpert(corner=C)``, the same expert held to one corner, as a dataset of the task
``pusher`` (or ``--task pusher-close``: the same episodes through that view's camera, for a
visual reward's learner; its ``config`` records the corner as ``expert_options``). A study
records the same with ``expert_options: {pusher-close: {corner: 1}}``.

    .venv/bin/python experiments/pusher_corner_demos.py --corner 1 --episodes 200 --out D.h5
"""

from __future__ import annotations

import argparse

from visreward.demos.collect import collect
from visreward.demos.dataset import save_dataset
from visreward.tasks import get_task


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--corner", type=float, choices=(1.0, -1.0), required=True)
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--task", default="pusher", choices=("pusher", "pusher-close"))
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    ds = collect(get_task(a.task), a.episodes, seed=a.seed, expert_options={"corner": a.corner})
    save_dataset(ds, a.out)
    ok = sum(e.episode_success for e in ds.episodes)
    print(f"{a.out}: {len(ds.episodes)} episodes, {ok} successful (corner {a.corner:+.0f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
