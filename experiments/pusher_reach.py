"""How near do a Pusher policy's fingertips come to the object? (issue 33)

A policy that never touches the object leaves -D_P flat, so no reward that reads D_P (the
oracle's, or a classifier's success) can tell it anything. For the scripted expert and for
each trained run folder given, over ``--episodes`` test seeds (1 000 000 + i, the
deterministic action): the planar distance of the arm's fingertips (``tips_arm``) from the
object's centre, its minimum over the episode and at the last step, and D_P at the start,
its minimum and at the last step, each averaged over the episodes. The object's radius is
5 cm, so a minimum near 5 cm means contact.

    .venv/bin/python experiments/pusher_reach.py [RUN ...] [--task pusher-close] [--episodes 10]
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from visreward.agents.spec import load_run
from visreward.demos.collect import episode_policy
from visreward.tasks import get_task

TEST_SEED = 1_000_000


def _tip_to_object(env: Any) -> float:
    d = env.unwrapped.data
    return float(np.linalg.norm(d.body("tips_arm").xpos[:2] - d.body("object").xpos[:2]))


Act = Callable[[Any, np.ndarray], np.ndarray]


def distances(task: Any, policy: Callable[[Any, int], Act], episodes: int) -> np.ndarray:
    """Mean over ``episodes`` of (min tip-object, last tip-object, D_P start, min D_P,
    last D_P), metres; ``policy(env, seed)``, called after each reset, gives the episode's
    ``act(env, obs)``."""
    env = task.make_env(render=False)
    rows = []
    for i in range(episodes):
        obs, _ = env.reset(seed=TEST_SEED + i)
        act = policy(env, TEST_SEED + i)
        tip, dp = [], [task.measure(env)]
        for _ in range(task.episode_steps):
            obs, *_ = env.step(act(env, obs))
            tip.append(_tip_to_object(env))
            dp.append(task.measure(env))
        rows.append((min(tip), tip[-1], dp[0], min(dp), dp[-1]))
    env.close()
    return np.asarray(rows).mean(0)


def _run(run: Path) -> Callable[[Any, int], Act]:
    """A trained run's deterministic action."""
    _, model = load_run(run)
    return lambda env, seed: lambda e, o: model.predict(o, deterministic=True)[0]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="*", type=Path)
    p.add_argument("--task", default="pusher-close")
    p.add_argument("--episodes", type=int, default=10)
    args = p.parse_args()
    task = get_task(args.task)
    print(f"{'policy':<60} min tip-obj  last tip-obj  D_P start  min D_P  last D_P  [m]")
    for name, policy in (("scripted expert", partial(episode_policy, task)),
                         *((str(r), _run(r)) for r in args.runs)):
        m = distances(task, policy, args.episodes)
        print(f"{name:<60} " + "  ".join(f"{v:10.3f}" for v in m))


if __name__ == "__main__":
    main()
