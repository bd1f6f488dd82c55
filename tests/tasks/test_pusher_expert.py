"""The Pusher expert on a few seeded episodes, driven as the demos are recorded (seeded
reset, ``expert.reset(env.unwrapped, default_rng(seed))``), without rendering.

Success rates over 100 training and 100 test seeds are in docs/results/tasks.md ("Pusher's
scripted expert", ``benchmarks/pusher_expert.py``); the seeds here are ones it solves
(seed 0, the longest push of the training seeds, still ends 3 cm short), and one noisy
episode checks that ``noise`` still perturbs the actions.
"""

from __future__ import annotations

import numpy as np
import pytest

from visreward.tasks import SUCCESS_WINDOW, episode_success, get_task


def _run(seed: int, noise: float = 0.0,
         corner: float | None = None) -> tuple[float, np.ndarray]:
    task = get_task("pusher")
    env = task.make_env(render=False)
    try:
        obs, _ = env.reset(seed=seed)
        assert task.expert is not None
        expert = task.expert()
        expert.noise = noise
        expert.corner = corner
        expert.reset(env.unwrapped, np.random.default_rng(seed))
        start = task.measure(env)
        measures = []
        for _ in range(task.episode_steps):
            obs, *_ = env.step(expert.act(env.unwrapped, obs))
            measures.append(task.measure(env))
    finally:
        env.close()
    return start, np.asarray(measures)


@pytest.mark.parametrize("seed", [1, 6, 7, 1_000_000])
def test_pusher_expert_succeeds(seed: int) -> None:
    start, measures = _run(seed)
    assert start > 0.17  # Pusher-v5 draws the object at least 0.17 m from the goal
    assert episode_success(measures, get_task("pusher").threshold), measures[-SUCCESS_WINDOW:]


def test_pusher_expert_is_deterministic() -> None:
    np.testing.assert_array_equal(_run(1)[1], _run(1)[1])


def test_pusher_expert_noise_changes_the_episode() -> None:
    assert not np.array_equal(_run(1, noise=0.5)[1], _run(1)[1])


def test_pusher_expert_held_to_one_corner_pushes_with_it() -> None:
    """Seed 2's own choice is the corner -1; held to +1 the expert still succeeds, with
    another episode; a corner other than +1 / -1 is refused."""
    from visreward.tasks.experts import PusherExpert

    held = _run(2, corner=1.0)[1]
    assert episode_success(held, get_task("pusher").threshold)
    assert not np.array_equal(held, _run(2)[1])
    np.testing.assert_array_equal(_run(2, corner=-1.0)[1], _run(2)[1])
    with pytest.raises(ValueError, match=r"corner must be None, 1 or -1, got 0\.5"):
        PusherExpert(corner=0.5)
