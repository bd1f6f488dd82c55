"""Measure the scripted experts of ``visreward.tasks.experts`` on seeded episodes.

For each task, runs ``--episodes`` episodes of 100 steps (seeds 0..N-1) and prints the
success rate (mean measure over the last 10 steps strictly below the threshold), the mean
episode length (first step whose measure is below the threshold; 100 when never), and the
mean / max of the final-10-step measure.

    MUJOCO_GL=egl .venv/bin/python benchmarks/experts_check.py --task pusher --episodes 100
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np

from visreward.tasks.experts import EXPERTS

STEPS = 100
WINDOW = 10


def _pendulum(env: Any) -> float:
    theta = float(env.state[0])
    return abs((theta + np.pi) % (2 * np.pi) - np.pi)


def _body_dist(a: str, b: str) -> Callable[[Any], float]:
    def measure(env: Any) -> float:
        return float(np.linalg.norm(env.get_body_com(a)[:2] - env.get_body_com(b)[:2]))

    return measure


def _fetch(env: Any) -> float:
    grip = env._utils.get_site_xpos(env.model, env.data, "robot0:grip")
    return float(np.linalg.norm(np.asarray(grip) - np.asarray(env.goal)))


TASKS: dict[str, tuple[str, Callable[[Any], float], float]] = {
    "pendulum": ("Pendulum-v1", _pendulum, 0.15),
    "reacher": ("Reacher-v5", _body_dist("fingertip", "target"), 0.01),
    "pusher": ("Pusher-v5", _body_dist("object", "goal"), 0.01),
    "fetch-reach": ("FetchReach-v4", _fetch, 0.01),
}


def run_task(name: str, episodes: int, noise: float = 0.0, verbose: bool = False) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes of the expert for ``name`` and summarise them."""
    env_id, measure, threshold = TASKS[name]
    if name == "fetch-reach":
        import gymnasium_robotics

        gym.register_envs(gymnasium_robotics)
    env = gym.make(env_id, max_episode_steps=STEPS)
    expert = EXPERTS[name](noise=noise)
    finals, lengths = [], []
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        expert.reset(env.unwrapped, np.random.default_rng(seed))
        values = []
        for _ in range(STEPS):
            action = expert.act(env.unwrapped, obs)
            assert env.action_space.contains(action), (name, action)
            obs, _, _, _, _ = env.step(action)
            values.append(measure(env.unwrapped))
        final = float(np.mean(values[-WINDOW:]))
        below = np.flatnonzero(np.asarray(values) < threshold)
        finals.append(final)
        lengths.append(int(below[0]) + 1 if below.size else STEPS)
        if verbose:
            print(f"  seed {seed:3d}: final {final:.4f}  length {lengths[-1]:3d}")
    env.close()
    arr = np.asarray(finals)
    return {
        "task": name,
        "success": float(np.mean(arr < threshold) * 100.0),
        "length": float(np.mean(lengths)),
        "mean": float(arr.mean()),
        "median": float(np.median(arr)),
        "p90": float(np.quantile(arr, 0.9)),
        "max": float(arr.max()),
        "failed": [i for i, f in enumerate(finals) if f >= threshold],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--task", choices=sorted(TASKS), default=None, help="one task (default all)"
    )
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--noise", type=float, default=0.0, help="expert action noise")
    parser.add_argument("--verbose", action="store_true", help="print every episode")
    args = parser.parse_args()
    names = [args.task] if args.task else list(TASKS)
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
