"""Recording demonstrations: scripted experts (and optional non-expert negatives).

Every frame is rendered *after* its step, so it shows the state that the step produced and
that the label describes (the authors' code rendered before the step: a one-step lag).
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from visreward.demos.dataset import DemoDataset, Episode
from visreward.errors import ConfigError, UnknownNameError
from visreward.provenance import provenance
from visreward.tasks import Task, episode_length, episode_success, get_task
from visreward.tasks.base import flat_obs
from visreward.tasks.rendering import render_rgb

TRAIN_SEED = 0
"""Base seed of the paper-default training demonstrations (episode i uses seed + i)."""
TEST_SEED = 1_000_000
"""Base seed of the test demonstrations: disjoint from the training seeds."""
NOISY_EXPERT_NOISE = 0.5
"""Action-noise scale (fraction of the action range) of the noisy-expert negatives."""
SLOW_EXPERT_SCALES = (0.1, 0.3)
"""Range of the factor that a ``slow-expert`` episode scales the expert's every action by
(drawn once per episode from its seed): the same approach, over many more frames."""
WANDER_HOLD = 10
"""Steps each random action of a ``wander`` episode is held: a held action carries the robot
to its workspace's edges (fresh random actions each step only jitter it about its start),
where a learning policy's first exploits were found (beyond the paper)."""


def episode_policy(task: Task, env: gym.Env, seed: int, kind: str = "expert",
                   expert_options: dict[str, Any] | None = None,
                   ) -> Callable[[gym.Env, Any], np.ndarray]:
    """The (env, obs) -> action policy of an episode of ``kind`` in ``env``, just reset
    with ``seed``: what :func:`record_episode` acts with (an experiment that steps the
    episode itself, without recording frames, acts with the same). The expert kinds act
    with ``task.make_expert(expert_options)``."""
    if kind == "random":
        return lambda _e, _o: np.asarray(env.action_space.sample())
    if kind == "wander":
        held: list[np.ndarray] = []

        def wander(_e: gym.Env, _o: Any) -> np.ndarray:
            if len(held) % WANDER_HOLD == 0:
                held.append(np.asarray(env.action_space.sample()))
            else:
                held.append(held[-1])
            return held[-1]

        return wander
    expert = task.make_expert(expert_options)
    if kind == "noisy-expert" and hasattr(expert, "noise"):
        expert.noise = NOISY_EXPERT_NOISE
    rng = np.random.default_rng(seed)
    expert.reset(env.unwrapped, rng)
    scale = float(rng.uniform(*SLOW_EXPERT_SCALES)) if kind == "slow-expert" else 1.0
    return lambda e, o: scale * np.asarray(expert.act(e.unwrapped, o))


def record_episode(
    task: Task,
    env: gym.Env,
    seed: int,
    kind: str = "expert",
    policy: Callable[[gym.Env, Any], np.ndarray] | None = None,
    expert_options: dict[str, Any] | None = None,
) -> Episode:
    """Run one seeded episode of ``task`` in ``env`` and record it.

    ``kind`` selects the policy: "expert", "noisy-expert", "slow-expert" (the expert's
    actions scaled down, see :data:`SLOW_EXPERT_SCALES`), "random" or "wander" (random
    actions each held :data:`WANDER_HOLD` steps); ``policy`` (env, obs) -> action overrides
    it (e.g. a trained agent). ``expert_options``: :meth:`Task.make_expert`'s.
    """
    obs, _ = env.reset(seed=seed)
    reset_state = flat_obs(env, obs)
    env.action_space.seed(seed)
    act = policy or episode_policy(task, env, seed, kind, expert_options)
    frames, measures, states, actions = [], [], [], []
    for _ in range(task.episode_steps):
        action = np.asarray(act(env, obs), dtype=np.float32)
        obs, _r, terminated, _truncated, _info = env.step(action)
        frames.append(render_rgb(env))
        measures.append(task.measure(env))
        states.append(flat_obs(env, obs))
        actions.append(action)
        if terminated:
            raise RuntimeError(f"{task.env_id} terminated early; visreward tasks never do")
    m = np.asarray(measures, dtype=np.float64)
    t = len(m)
    return Episode(
        frames=np.stack(frames),
        success=m < task.threshold,
        progress=(np.arange(t, dtype=np.float32) / max(t - 1, 1)).astype(np.float32),
        measures=m,
        states=np.stack(states),
        actions=np.stack(actions),
        dense=np.array([task.dense_reward(x) for x in m], dtype=np.float32),
        sparse=np.array([task.sparse_reward(x) for x in m], dtype=np.float32),
        seed=int(seed),
        kind=kind,
        episode_success=episode_success(m, task.threshold),
        episode_length=episode_length(m, task.threshold),
        reset_state=reset_state,
    )


_RECORDER: dict[str, Any] = {}
"""In a recording worker: its task and rendering env (:func:`_start_recorder`)."""


def _start_recorder(name: str, threshold: float, plugins: list[str],
                    plugin_path: list[str], expert_options: dict[str, Any] | None) -> None:
    """A recording worker's start: the driver's plugins, then the task and its env."""
    from visreward.plugins import load_plugins

    load_plugins(plugins, source="demos worker", search_path=plugin_path)
    task = get_task(name, threshold=threshold)
    _RECORDER.update(task=task, env=task.make_env(render=True), options=expert_options)


def _record_in_worker(kind: str, seed: int) -> Episode:
    return record_episode(_RECORDER["task"], _RECORDER["env"], seed, kind,
                          expert_options=_RECORDER["options"])


def _by_name(task: Task) -> bool:
    """Whether a worker process rebuilds ``task`` from its name and threshold (a task made
    in code and not registered cannot be sent to one)."""
    try:
        return get_task(task.name, threshold=task.threshold).describe() == task.describe()
    except UnknownNameError:  # not registered under its name
        return False


def _recorded(task: Task, plan: list[tuple[str, int]], workers: int,
              expert_options: dict[str, Any] | None = None) -> Iterator[Episode]:
    """The episodes of ``plan`` in its order, recorded in this process or, with
    ``workers > 1``, in that many spawned processes (each episode depends on its seed
    alone, so the episodes are the same)."""
    if workers <= 1 or len(plan) < 2 or not _by_name(task):
        env = task.make_env(render=True)
        try:
            for kind, s in plan:
                yield record_episode(task, env, s, kind, expert_options=expert_options)
        finally:
            env.close()
        return
    from visreward.plugins import for_workers

    found = for_workers()
    with ProcessPoolExecutor(
        max_workers=min(workers, len(plan)), mp_context=mp.get_context("spawn"),
        initializer=_start_recorder,
        initargs=(task.name, task.threshold, found["plugins"], found["plugin_path"],
                  expert_options),
    ) as pool:
        futures = [pool.submit(_record_in_worker, kind, s) for kind, s in plan]
        for f in futures:
            yield f.result()


def collect(
    task: Task,
    episodes: int,
    seed: int = TRAIN_SEED,
    *,
    random_episodes: int = 0,
    noisy_episodes: int = 0,
    wander_episodes: int = 0,
    slow_episodes: int = 0,
    progress: bool = True,
    workers: int = 1,
    expert_options: dict[str, Any] | None = None,
) -> DemoDataset:
    """Record ``episodes`` expert episodes (seeds ``seed``, ``seed + 1``, ...), then the
    optional extra episodes (noisy-expert, random, wander, slow-expert), each marked with
    its kind. ``workers > 1`` records them in that many processes: the same episodes (each
    depends on its seed alone), in the same order, about ``workers`` times sooner on as
    many free cores. ``expert_options``: the expert's constructor keywords
    (:meth:`Task.make_expert`; e.g. ``{"corner": 1}`` holds Pusher's expert to one corner),
    recorded in the dataset's ``config``."""
    for name, n, low in (
        ("episodes", episodes, 1),
        ("random_episodes", random_episodes, 0),
        ("noisy_episodes", noisy_episodes, 0),
        ("wander_episodes", wander_episodes, 0),
        ("slow_episodes", slow_episodes, 0),
    ):
        if not isinstance(n, int) or n < low:
            raise ConfigError(f"{name} must be an integer >= {low}, got {n!r}")
    if not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers must be an integer >= 1, got {workers!r}")
    if expert_options:
        task.make_expert(expert_options)  # refused before any episode
    # one seed per episode, consecutive in this order of kinds (the order fixes the seeds)
    counts = (("expert", episodes), ("noisy-expert", noisy_episodes),
              ("random", random_episodes), ("wander", wander_episodes),
              ("slow-expert", slow_episodes))
    kinds = [kind for kind, n in counts for _ in range(n)]
    plan = [(kind, seed + i) for i, kind in enumerate(kinds)]
    recorded: list[Episode] = []
    with tqdm(total=len(plan), desc=f"demos {task.name}", unit="ep",
              disable=not progress) as bar:
        for ep in _recorded(task, plan, workers, expert_options or None):
            recorded.append(ep)
            ok = sum(e.episode_success for e in recorded if e.kind == "expert")
            bar.set_postfix(expert_success=f"{ok}/{sum(e.kind == 'expert' for e in recorded)}")
            bar.update()
    return DemoDataset(
        episodes=tuple(recorded),
        task=task.describe(),
        seed=seed,
        created_by=provenance(),
        config={
            "episodes": episodes,
            "random_episodes": random_episodes,
            "noisy_episodes": noisy_episodes,
            "noisy_noise": NOISY_EXPERT_NOISE,
            **({"wander_episodes": wander_episodes, "wander_hold": WANDER_HOLD}
               if wander_episodes else {}),
            **({"slow_episodes": slow_episodes, "slow_scales": list(SLOW_EXPERT_SCALES)}
               if slow_episodes else {}),
            **({"expert_options": dict(expert_options)} if expert_options else {}),
        },
    )
