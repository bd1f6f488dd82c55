"""Measure the registered tasks' scripted experts on seeded episodes.

For each task of ``visreward.tasks.TASKS`` that has an expert, runs ``--episodes`` episodes
(seeds 0..N-1) in the env of ``Task.make_env(render=False)`` (so with the task's own setup,
e.g. Fetch's ``ReachableGoal``) and prints the success rate (``episode_success``: mean of
``Task.measure`` over the last 10 steps strictly below ``Task.threshold``), the mean episode
length (``episode_length``: first step whose measure is below the threshold; the episode
length when never), and the mean / median / p90 / max of the final-10-step measure.

    MUJOCO_GL=egl .venv/bin/python experiments/experts_check.py --task pusher --episodes 100
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from visreward.tasks import (
    SUCCESS_WINDOW,
    TASKS,
    Task,
    episode_length,
    episode_success,
    get_task,
)


def expert_measures(task: Task, env: Any, seed: int, noise: float = 0.0) -> np.ndarray:
    """The measure after each step of one seeded expert episode, driven as
    :func:`visreward.demos.collect.record_episode` drives it (without rendering)."""
    if task.expert is None:
        raise ValueError(f"task {task.name!r} has no scripted expert")
    obs, _ = env.reset(seed=seed)
    expert = task.expert()
    if noise:
        expert.noise = noise  # type: ignore[attr-defined]
    expert.reset(env.unwrapped, np.random.default_rng(seed))
    values = []
    for _ in range(task.episode_steps):
        action = expert.act(env.unwrapped, obs)
        assert env.action_space.contains(action), (task.name, action)
        obs, _, terminated, _, _ = env.step(action)
        values.append(task.measure(env))
        if terminated:
            raise RuntimeError(f"{task.env_id} terminated early; visreward tasks never do")
    return np.asarray(values, dtype=np.float64)


def run_task(name: str, episodes: int, noise: float = 0.0, verbose: bool = False) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes of the expert of task ``name`` and summarise them."""
    task = get_task(name)
    env = task.make_env(render=False)
    finals, lengths, successes = [], [], []
    try:
        for seed in range(episodes):
            m = expert_measures(task, env, seed, noise)
            finals.append(float(m[-SUCCESS_WINDOW:].mean()))
            lengths.append(episode_length(m, task.threshold))
            successes.append(episode_success(m, task.threshold))
            if verbose:
                print(f"  seed {seed:3d}: final {finals[-1]:.4f}  length {lengths[-1]:3d}")
    finally:
        env.close()
    arr = np.asarray(finals)
    return {
        "task": name,
        "success": float(np.mean(successes) * 100.0),
        "length": float(np.mean(lengths)),
        "mean": float(arr.mean()),
        "median": float(np.median(arr)),
        "p90": float(np.quantile(arr, 0.9)),
        "max": float(arr.max()),
        "failed": [i for i, ok in enumerate(successes) if not ok],
    }


def main() -> None:
    with_expert = [n for n in TASKS.names() if TASKS.get(n).expert is not None]
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument(
        "--task", choices=with_expert, default=None, help="one task (default all)"
    )
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--noise", type=float, default=0.0, help="expert action noise")
    parser.add_argument("--verbose", action="store_true", help="print every episode")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    names = [args.task] if args.task else with_expert
    print(
        f"{'task':12s} {'success%':>8s} {'length':>7s} {'mean':>8s} {'median':>8s} "
        f"{'p90':>8s} {'max':>8s} {'sec':>6s}"
    )
    for name in names:
        start = time.perf_counter()
        r = run_task(name, args.episodes, args.noise, args.verbose)
        print(
            f"{name:12s} {r['success']:8.1f} {r['length']:7.1f} {r['mean']:8.4f} "
            f"{r['median']:8.4f} {r['p90']:8.4f} {r['max']:8.4f} "
            f"{time.perf_counter() - start:6.1f}"
        )
        if r["failed"]:
            print(f"  failed seeds: {r['failed']}")


if __name__ == "__main__":
    main()
