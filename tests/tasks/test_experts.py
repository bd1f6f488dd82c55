"""Every registered task's scripted expert, on the simulator, against a random policy.

Episodes are driven as :func:`visreward.demos.collect.record_episode` drives them (seeded
reset, ``expert.reset(env.unwrapped, default_rng(seed))``, the action space seeded for the
random policy) but in ``Task.make_env(render=False)`` envs, so nothing is rendered.

Floors measured with ``experiments/experts_check.py`` (seeds 0..49): pendulum, reacher and
fetch-reach succeed in 100 % of episodes, pusher in 52 % (its seed 0 never reaches the
object; seeds 1 and 2 succeed), so pusher is held to the distance it removes instead.
"""

from __future__ import annotations

import numpy as np
import pytest

from visreward.tasks import SUCCESS_WINDOW, TASKS, Task, episode_success, get_task

SEEDS = (0, 1, 2)


def _episode(task: Task, env, seed: int, expert: bool) -> tuple[float, np.ndarray]:
    """(measure after reset, measure after each step) of one seeded episode."""
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    start = task.measure(env)
    if expert:
        assert task.expert is not None
        policy = task.expert()
        policy.reset(env.unwrapped, np.random.default_rng(seed))
    measures = []
    for _ in range(task.episode_steps):
        action = policy.act(env.unwrapped, obs) if expert else env.action_space.sample()
        assert env.action_space.contains(action)
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
        measures.append(task.measure(env))
    return start, np.asarray(measures, dtype=np.float64)


BUILTIN = {"pendulum", "reacher", "pusher", "fetch-reach"}


def test_every_builtin_task_has_an_expert():
    # a subset: a plugin loaded earlier in the same pytest process (the README's
    # mountain-car example) may have registered tasks of its own
    assert set(TASKS.names()) >= BUILTIN
    assert all(get_task(n).expert is not None for n in BUILTIN)


@pytest.mark.parametrize("name", TASKS.names())
def test_expert_beats_random_policy(name: str) -> None:
    task = get_task(name)
    env = task.make_env(render=False)
    try:
        runs = [(_episode(task, env, s, True), _episode(task, env, s, False)) for s in SEEDS]
    finally:
        env.close()
    starts = np.array([start for (start, _), _ in runs])
    expert = np.array([m[-SUCCESS_WINDOW:].mean() for (_, m), _ in runs])
    random = np.array([m[-SUCCESS_WINDOW:].mean() for _, (_, m) in runs])
    random_start = np.array([start for _, (start, _) in runs])
    np.testing.assert_array_equal(random_start, starts)  # same seeds, same initial states
    successes = [episode_success(m, task.threshold) for (_, m), _ in runs]
    if name.startswith("pusher"):  # pusher and its views: the same env and expert
        # the distance the expert removes: >= 90 % in at least 2 of 3 episodes (seeds 1, 2:
        # 98.6 % and 96.8 %; seed 0: 0 %); a random arm never reaches the object
        reduction = 1.0 - expert / starts
        assert (reduction >= 0.9).sum() >= 2, reduction
        assert (1.0 - random / starts).max() < 0.5, random / starts
        assert sum(successes) >= 1, expert
    else:
        assert all(successes), expert
        # the expert ends well inside the threshold, a random policy far outside it
        assert expert.max() < 0.1 * task.threshold, expert
        assert random.min() > 2 * task.threshold, random
