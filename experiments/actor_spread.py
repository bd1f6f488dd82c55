"""How much does a trained SAC actor still explore? Its spread on demonstration states.

    .venv/bin/python experiments/actor_spread.py --demos D.h5 RUN [RUN ...] [--episodes 20]

For each finished run folder (SAC on SBX), the actor's Gaussian (before the tanh) on the
states of the first ``--episodes`` demonstrations of ``D``: the median and 90th percentile
of its standard deviation over states and action dimensions, and the share of mean actions
beyond 0.95 in the policy's [-1, 1] units. Its training actions are the tanh of draws from
that Gaussian, so a spread of 0.001 explores about 0.001 of the action range. Issue 33
(docs/results/pusher.md, session 29): the BC term on SAC's sample pulls the spread to about
0.001 on Pusher, where ``bc_on_mean`` leaves it to SAC's entropy term.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from visreward.agents.spec import load_run
from visreward.demos.dataset import load_dataset


def spread(run: Path, obs: np.ndarray) -> dict[str, float]:
    """The run's actor on ``obs``: its Gaussian's std (median, p90) and saturated means."""
    _, model = load_run(run)
    actor = model.policy.actor_state
    dist = actor.apply_fn(actor.params, obs)
    std = np.asarray(dist.distribution.stddev())
    mode = np.asarray(dist.mode())
    return {"std_median": float(np.median(std)), "std_p90": float(np.percentile(std, 90)),
            "saturated": float((np.abs(mode) > 0.95).mean())}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", type=Path, nargs="+")
    p.add_argument("--demos", required=True, help="demonstrations (.h5) of the runs' task")
    p.add_argument("--episodes", type=int, default=20)
    a = p.parse_args(argv)
    episodes = load_dataset(a.demos).episodes[: a.episodes]
    obs = np.concatenate([e.states[:-1] for e in episodes]).astype(np.float32)
    print(f"{len(obs)} states of {len(episodes)} demonstrations\n")
    print("| run | spread (std), median | p90 | mean actions beyond 0.95 |")
    print("|---|---|---|---|")
    for run in a.runs:
        s = spread(run, obs)
        print(f"| {run} | {s['std_median']:.4f} | {s['std_p90']:.4f} | {s['saturated']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
