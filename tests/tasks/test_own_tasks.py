"""Tasks beyond the four: an env that terminates, a render of another size than 160x160."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from PIL import Image

from visreward.errors import ConfigError
from visreward.rewards import TaskEnv
from visreward.tasks import Task, episode_length, episode_success
from visreward.tasks.rendering import render_rgb
from visreward.tasks.termination import HELD_KEY

FLAG_X = 0.45


def _to_flag(env) -> float:
    return max(0.0, FLAG_X - float(env.unwrapped.state[0]))


def car(render_fit=None) -> Task:
    """MountainCarContinuous: terminates at the flag, draws 400x600 frames (not registered)."""
    return Task(name="test-car", env_id="MountainCarContinuous-v0", measure=_to_flag,
                threshold=0.05, camera=None, render_fit=render_fit)


def rock(env) -> np.ndarray:
    """Push the way the car moves, left first: at the flag in under 90 steps."""
    return np.array([1.0 if env.unwrapped.state[1] > 0 else -1.0], dtype=np.float32)


def test_a_terminating_env_holds_its_terminal_state_to_the_end():
    task = car("resize")
    env = task.make_env(render=True)
    env.reset(seed=0)
    measures, obs_seq, frames, held = [], [], [], []
    for t in range(1, task.episode_steps + 1):
        obs, _, terminated, truncated, info = env.step(rock(env))
        assert not terminated  # the env's termination is held, never passed on
        assert truncated == (t == task.episode_steps)
        measures.append(task.measure(env))
        obs_seq.append(obs)
        held.append(info.get(HELD_KEY))
        frames.append(render_rgb(env))
    k = next(i for i, h in enumerate(held) if h is not None)  # 0-based terminal step
    assert k + 1 < 90 and held[k:] == [k + 1] * (len(held) - k)
    assert all(np.array_equal(o, obs_seq[k]) for o in obs_seq[k:])
    assert measures[k:] == [0.0] * (len(measures) - k)
    assert all(np.array_equal(f, frames[k]) for f in frames[k:])
    assert not np.array_equal(frames[k - 1], frames[k])
    m = np.asarray(measures)
    assert episode_success(m, task.threshold)
    assert episode_length(m, task.threshold) <= k + 1
    env.reset(seed=1)  # a new episode steps the env again
    _, _, _, _, info = env.step(rock(env))
    assert HELD_KEY not in info
    env.close()


def test_the_held_env_passes_the_env_checker():
    task = car("resize")
    check_env(TaskEnv(task.make_env(render=False), task, "dense"), skip_render_check=True)


def test_a_render_of_another_size_needs_a_declared_fit():
    env = car().make_env(render=True)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=r"'test-car' renders 400x600 frames.*render_fit"):
        render_rgb(env)
    env.close()
    with pytest.raises(ConfigError, match="render_fit must be one of resize, center-crop"):
        car("stretch")


@pytest.mark.parametrize("fit", ["resize", "center-crop"])
def test_declared_fits(fit):
    env = car(fit).make_env(render=True)
    env.reset(seed=0)
    raw = env.unwrapped.render()
    assert raw.shape == (400, 600, 3)
    if fit == "center-crop":
        raw = raw[:, 100:500]  # the centred 400x400 square
    want = np.asarray(Image.fromarray(raw).resize((160, 160), Image.Resampling.BILINEAR))
    frame = render_rgb(env)
    assert frame.shape == (160, 160, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame, want)
    env.close()
