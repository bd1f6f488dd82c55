"""Fixed-length episodes from envs that terminate (e.g. on reaching their goal).

visreward's episodes last ``Task.episode_steps`` steps, as in the paper, and its episode
metrics read the last steps of every episode (:func:`~visreward.tasks.episode_success`).
An env that terminates early is therefore *held*: from the step on which it terminates,
its terminal state stands for the rest of the episode (the goal reached stays reached).
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym

HELD_KEY = "held_since"
"""``info`` key, from the terminal step on: the (1-based) step on which the env terminated."""


class HoldTerminalState(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Turn an env's termination into a held terminal state, ``max_steps`` steps long.

    Until the wrapped env terminates, steps pass through (with ``terminated=False``). From
    then on every step returns the terminal observation and ``info`` (plus
    :data:`HELD_KEY`), reward 0.0 and ``terminated=False`` *without stepping the env*, so the
    unwrapped env keeps its terminal state and a task's measure and frames read it as they
    read any state. The episode ends by truncation after ``max_steps`` steps.
    """

    def __init__(self, env: gym.Env, max_steps: int) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, max_steps=max_steps)
        gym.Wrapper.__init__(self, env)
        if max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps}")
        self.max_steps = int(max_steps)
        self._t = 0
        self._held: tuple[Any, dict[str, Any]] | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        self._t, self._held = 0, None
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        self._t += 1
        if self._held is not None:
            obs, info = self._held
            return obs, 0.0, False, self._t >= self.max_steps, dict(info)
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated:
            info = {**info, HELD_KEY: self._t}
            self._held = (obs, info)
        return obs, reward, False, bool(truncated) or self._t >= self.max_steps, info
