"""Does a trained actor sit on the corners of its action box?

    .venv/bin/python experiments/actor_saturation.py RUN [RUN ...] [--episodes 5]

For each finished run folder, runs its final deterministic policy on seeded test episodes
(the learning curve's seeds) and prints the share of action values beyond 0.99 in the
policy's [-1, 1] units, the most common action's share of the steps and the median final
measure. A saturated actor (TD3's failure mode on Reacher, docs/results/tuning.md) puts
every value beyond 0.99, on one corner; a working one 2-3%. Used by
docs/results/demos-in-learner.md for the TD3 check.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from visreward.agents.spec import CURVE_SEED, env_factory, load_run
from visreward.tasks import get_task


def saturation(run: Path, episodes: int) -> dict[str, float]:
    spec, model = load_run(run)
    task = get_task(spec.task, threshold=spec.threshold)
    env = env_factory(spec, render=False)()
    actions, finals = [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=CURVE_SEED + i)
        for _ in range(task.episode_steps):
            a, _ = model.predict(obs, deterministic=True)
            actions.append(model.policy.scale_action(a))
            obs, *_ = env.step(a)
        finals.append(task.measure(env.unwrapped))
    env.close()
    acts = np.asarray(actions)
    corners = Counter(tuple(np.sign(a).astype(int)) for a in acts if np.all(np.abs(a) > 0.99))
    top = corners.most_common(1)[0][1] / len(acts) if corners else 0.0
    return {"beyond_0.99": float(np.mean(np.abs(acts) > 0.99)), "top_corner": top,
            "median_final": float(np.median(finals))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--episodes", type=int, default=5)
    args = ap.parse_args()
    for run in args.runs:
        s = saturation(run, args.episodes)
        print(f"{run}: {100 * s['beyond_0.99']:.1f}% of action values beyond 0.99, "
              f"{100 * s['top_corner']:.1f}% of steps on one corner, median final measure "
              f"{s['median_final']:.4f}")


if __name__ == "__main__":
    main()
