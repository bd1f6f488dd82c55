"""A task of your own, as a plugin: Gymnasium's MountainCarContinuous-v0, which visreward
does not ship. A car in a valley must rock itself up to the flag on the right-hand hill.

Name this module once and every command, and every worker of a study, sees the task::

    visreward --plugin examples/my_tasks.py tasks              # a path, from the repo root
    PYTHONPATH=examples visreward --plugin my_tasks tasks      # or a module name
    PYTHONPATH=examples visreward study run examples/my_study.yaml   # plugins: [my_tasks]

Two things set it apart from the four built-in tasks:

* the env *terminates* when the car reaches the flag; ``Task.make_env`` holds that
  terminal state to the end of the fixed 100-step episode (the car stays at the flag), so
  the episode metrics read the last 10 steps as for any task;
* it draws 400x600 frames with pygame; ``render_fit="resize"`` declares that they are
  scaled to the 160x160 that classifiers take (without it, the first frame is an error
  naming its size).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from visreward.tasks import Task, register_task

FLAG_X = 0.45
"""The flag's position (MountainCarContinuous-v0's ``goal_position``)."""


def car_to_flag(env: gym.Env) -> float:
    """The oracle measure: how far the car is left of the flag (0 once it is there)."""
    position = float(env.unwrapped.state[0])  # type: ignore[attr-defined]
    return max(0.0, FLAG_X - position)


class RockingExpert:
    """Push the way the car moves (it gains energy on every swing), left first: the flag
    is reached in 77 to 86 steps from every start. ``noise`` (a fraction of the action
    range) makes the noisy-expert negatives of ``demos collect --noisy``."""

    noise = 0.0

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.rng = rng

    def act(self, env: Any, obs: Any) -> np.ndarray:
        velocity = float(env.state[1])
        push = 1.0 if velocity > 0 else -1.0
        if self.noise:
            push += self.noise * 2.0 * float(self.rng.standard_normal())
        return np.clip(np.array([push], dtype=np.float32), -1.0, 1.0)


register_task(
    Task(
        name="mountain-car",
        env_id="MountainCarContinuous-v0",
        measure=car_to_flag,
        threshold=0.05,  # success within 0.05 of the flag (the env terminates at the flag)
        camera=None,  # a 2-D env: it draws its own view
        expert=RockingExpert,
        measure_name="flag - x",
        render_fit="resize",
    )
)
