"""``visreward evaluate``: the paper's Table 4 and Table 5 quantities for a trained run.

The deterministic policy runs on seeded test episodes (seeds from ``TEST_EPISODE_SEED``,
disjoint from training and learning-curve seeds). Each step computes the run's own reward,
so the test time per step includes rendering and the classifier for visual runs, as in the
paper's Table 5.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from visreward.agents.algos import ALGORITHMS
from visreward.agents.spec import (
    TEST_EPISODE_SEED,
    RunSpec,
    env_factory,
    load_classifier,
    write_json_atomic,
)
from visreward.errors import ConfigError
from visreward.provenance import provenance
from visreward.rewards import VisualReward, get_reward
from visreward.tasks import episode_length, episode_success, get_task


def evaluate_run(
    run_dir: str | Path, episodes: int = 1000, progress: bool = True
) -> dict[str, Any]:
    """Evaluate the final model of ``run_dir`` and write ``eval.json`` there."""
    run_dir = Path(run_dir)
    if not isinstance(episodes, int) or episodes < 1:
        raise ConfigError(f"episodes must be a positive integer, got {episodes!r}")
    if not (run_dir / "model.zip").exists() or not (run_dir / "config.json").exists():
        raise ConfigError(f"{str(run_dir)!r} holds no finished run (model.zip, config.json)")
    spec = RunSpec.from_dict(json.loads((run_dir / "config.json").read_text())["spec"])
    task = get_task(spec.task, threshold=spec.threshold)
    reward = get_reward(spec.reward)
    classifier = load_classifier(spec)
    env = env_factory(spec)()
    if reward.visual:
        assert classifier is not None
        env = VisualReward(env, classifier, reward)
    model = ALGORITHMS.get(spec.algo).cls.load(run_dir / "model.zip", device="cpu")
    succ, lens = [], []
    returns: dict[str, list[float]] = {"dense": [], "sparse": []}
    if reward.visual:
        returns.update({"visual-dense": [], "visual-sparse": []})
    step_time, steps = 0.0, 0
    for i in tqdm(range(episodes), desc=f"eval {spec.slug}", disable=not progress, unit="ep"):
        obs, _ = env.reset(seed=TEST_EPISODE_SEED + i)
        measures, probs = [], []
        done = False
        while not done:
            t0 = time.perf_counter()
            action, _ = model.predict(obs, deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            step_time += time.perf_counter() - t0
            steps += 1
            measures.append(info["oracle_measure"])
            if "success_prob" in info:
                probs.append(info["success_prob"])
            done = term or trunc
        m = np.asarray(measures)
        succ.append(episode_success(m, task.threshold))
        lens.append(episode_length(m, task.threshold))
        returns["dense"].append(float(-m.sum()))
        returns["sparse"].append(float(np.where(m < task.threshold, 0.0, -1.0).sum()))
        if probs:
            p = np.asarray(probs)
            returns["visual-dense"].append(float((2 * p - 1).sum()))
            returns["visual-sparse"].append(float(np.where(p >= 0.5, 0.0, -1.0).sum()))
    env.close()
    result = {
        "slug": spec.slug,
        "episodes": episodes,
        "success_rate": float(np.mean(succ)),
        "mean_episode_length": float(np.mean(lens)),
        "mean_return": {k: float(np.mean(v)) for k, v in returns.items()},
        "test_ms_per_step": 1000.0 * step_time / max(steps, 1),
        "test_seed_base": TEST_EPISODE_SEED,
        **provenance(),
    }
    write_json_atomic(run_dir / "eval.json", result)
    return result
