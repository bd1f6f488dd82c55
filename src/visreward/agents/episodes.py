"""One deterministic episode of a policy: what the learning curve and the test evaluation
both run."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym


def run_test_episode(
    model: Any, env: gym.Env, seed: int
) -> tuple[list[dict[str, Any]], float, float]:
    """One deterministic episode: (each step's ``info``, the env's return, seconds spent
    choosing actions and stepping, which includes rendering and the classifier)."""
    obs, _ = env.reset(seed=seed)
    infos: list[dict[str, Any]] = []
    ret, seconds = 0.0, 0.0
    done = False
    while not done:
        t0 = time.perf_counter()
        action, _ = model.predict(obs, deterministic=True)
        obs, r, term, trunc, info = env.step(action)
        seconds += time.perf_counter() - t0
        ret += float(r)
        infos.append(info)
        done = term or trunc
    return infos, ret, seconds
