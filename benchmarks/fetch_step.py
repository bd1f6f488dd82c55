"""Fetch's environment step with its robot joints read by index (``JointIndexedUtils``, what
``fetch-reach`` uses) against gymnasium-robotics' own name lookups, side by side in one run.

    .venv/bin/python benchmarks/fetch_step.py [--steps 2000] [--rounds 5]

One env, its ``_utils`` swapped between the two in turn each round (the same physics, the
same actions); prints the median ms per step of each, their ratio, and whether the two gave
the same observations.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np

from visreward.tasks import get_task


def _steps(env: Any, actions: np.ndarray) -> tuple[float, list[np.ndarray]]:
    """Seconds per step over ``actions`` from a seeded reset, and the observations."""
    obs, _ = env.reset(seed=0)
    seen = [obs["observation"]]
    t0 = time.perf_counter()
    for a in actions:
        obs, _, term, trunc, _ = env.step(a)
        seen.append(obs["observation"])
        if term or trunc:
            env.reset(seed=0)
    return (time.perf_counter() - t0) / len(actions), seen


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="fetch-reach")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args(argv)
    env = get_task(a.task).make_env(render=False)
    fetch = env.unwrapped
    sides = {"indexed": fetch._utils, "by name": fetch._utils._utils}
    actions = np.random.default_rng(0).uniform(-1, 1, (a.steps, 4)).astype(np.float32)
    times: dict[str, list[float]] = {k: [] for k in sides}
    obs: dict[str, list[np.ndarray]] = {}
    for _ in range(a.rounds):
        for name, utils in sides.items():
            fetch._utils = utils
            t, obs[name] = _steps(env, actions[: a.steps // 10] if not times[name] else actions)
            times[name].append(t)
    med = {k: 1000 * statistics.median(v[1:] or v) for k, v in times.items()}
    same = all(np.array_equal(x, y) for x, y in zip(obs["indexed"], obs["by name"], strict=True))
    print(f"{a.task}: {a.steps} steps x {a.rounds} rounds (the first, shorter, a warm-up)")
    for k, ms in med.items():
        print(f"| {k} | {ms:.3f} ms per step |")
    print(f"ratio (by name / indexed): {med['by name'] / med['indexed']:.2f}x; "
          f"the same observations: {same}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
