"""``visreward evaluate``: the paper's Table 4 and Table 5 quantities for a trained run.

The deterministic policy runs on seeded test episodes (seeds from ``TEST_EPISODE_SEED``,
disjoint from training and learning-curve seeds). Each step computes the run's own reward,
so the test time per step includes rendering and the classifier for visual runs, as in the
paper's Table 5.

Every return comes from the code that training uses: the run's own reward as its env
returns it; the other oracle rewards from the :class:`~visreward.rewards.TaskEnv` ``info``
fields (the task's own reward functions); the other visual rewards from each registered
:class:`~visreward.rewards.RewardSpec`'s transform of the classifier head it reads, at the
classifier's threshold, for those heads the run's classifier has (visual runs only).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from visreward.agents.episodes import run_test_episode
from visreward.agents.spec import (
    TEST_EPISODE_SEED,
    env_factory,
    load_classifier,
    load_run,
)
from visreward.errors import ConfigError
from visreward.io import write_json_atomic
from visreward.provenance import provenance
from visreward.rewards import RewardSpec, VisualReward, get_reward, reward_specs
from visreward.tasks import episode_length, episode_success, get_task


def episode_returns(
    infos: Sequence[dict[str, Any]],
    own: RewardSpec,
    own_return: float,
    threshold: float | None,
) -> dict[str, float]:
    """An episode's return under every reward it can be scored by, keyed by reward name.

    ``own`` (the run's reward) gets ``own_return`` (what its env returned). Oracle rewards
    sum their ``info`` field (a constant reward is left out: it is the same for every
    episode); visual rewards apply their transform to the per-step output of
    their head in ``info``, at the classifier's ``threshold`` (``None``: no classifier, so no
    visual return), and are left out when the classifier lacks that head.
    """
    out: dict[str, float] = {}
    for spec in reward_specs():
        if spec.name == own.name:
            out[spec.name] = float(own_return)
        elif spec.oracle:
            out[spec.name] = float(sum(spec.step_reward(i) for i in infos))
        elif spec.visual and threshold is not None and all(spec.head_info_key in i for i in infos):
            head = np.asarray([i[spec.head_info_key] for i in infos], dtype=np.float32)
            out[spec.name] = float(spec.reward(head, threshold).astype(np.float64).sum())
    return out


def evaluate_run(
    run_dir: str | Path, episodes: int = 1000, progress: bool = True
) -> dict[str, Any]:
    """Evaluate the final model of ``run_dir`` and write ``eval.json`` there."""
    run_dir = Path(run_dir)
    if not isinstance(episodes, int) or episodes < 1:
        raise ConfigError(f"episodes must be a positive integer, got {episodes!r}")
    spec, model = load_run(run_dir)
    task = get_task(spec.task, threshold=spec.threshold)
    reward = get_reward(spec.reward)
    classifier = load_classifier(spec, run_dir)  # a refining run's final version
    env = env_factory(spec)()
    if reward.visual:
        assert classifier is not None
        env = VisualReward(env, classifier, reward)
    threshold = None if classifier is None else classifier.threshold
    succ, lens = [], []
    returns: dict[str, list[float]] = {}
    step_time, steps = 0.0, 0
    for i in tqdm(range(episodes), desc=f"eval {spec.slug}", disable=not progress, unit="ep"):
        infos, ret, seconds = run_test_episode(model, env, TEST_EPISODE_SEED + i)
        step_time += seconds
        steps += len(infos)
        m = np.asarray([info["oracle_measure"] for info in infos])
        succ.append(episode_success(m, task.threshold))
        lens.append(episode_length(m, task.threshold))
        for name, value in episode_returns(infos, reward, ret, threshold).items():
            returns.setdefault(name, []).append(value)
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
