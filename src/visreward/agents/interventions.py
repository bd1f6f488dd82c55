"""Interventions as in HIL-SERL (Luo et al. 2024), beyond the paper.

In HIL-SERL a person with a joystick watches the robot learn and takes over when it goes
wrong; the transitions of a take-over join the demonstration buffer (and the online one),
so the learner sees corrections from the states its own policy reaches.

Here an :class:`Intervener` decides, step by step, whether to take over and with which
action. :class:`ScriptedIntervener` stands in for the person: in a share of a run's first
episodes the task's scripted expert takes over after some policy steps, to the episode's
end. A person's intervener implements the same two methods (``begin``, ``act``), e.g. by
reading a joystick in ``act``, and is given to :func:`visreward.agents.train.train_run`.

:class:`Intervene` is the env wrapper that asks the intervener at every step and steps the
env with its action where it takes over; such a step's ``info["intervention"]`` holds the
action taken, which :class:`~visreward.agents.demo_buffer.DemoReplayBuffer` stores in place
of the policy's and copies into its demonstrations.

Hyperparameter keys (visreward's own; off-policy runs with ``demo_ratio`` > 0):
``intervene_episodes`` (each env's first N episodes may be taken over; 0, the default, is
off), ``intervene_share`` (the chance that one of them is, drawn per episode from the run's
seed; default 1) and ``intervene_after`` (the policy's steps before the take-over; default 0).
"""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from visreward.errors import ConfigError
from visreward.tasks.base import Task


class Intervener(Protocol):
    """Who may take over a training episode (a scripted expert, or a person)."""

    def begin(self, env: gym.Env, episode: int) -> None:
        """A new episode, the ``episode``-th of this env (0-based), has just been reset."""

    def act(self, env: gym.Env, obs: Any, t: int) -> np.ndarray | None:
        """The action to take at step ``t`` in place of the policy's, or ``None``."""


class ScriptedIntervener:
    """The task's scripted expert takes over, after ``after`` policy steps, in each of the
    first ``episodes`` episodes with probability ``share`` (drawn from ``seed`` and the
    episode's index, so a resumed run draws the same)."""

    def __init__(self, task: Task, episodes: int, share: float = 1.0, after: int = 0,
                 seed: int | list[int] = 0) -> None:
        if task.expert is None:
            raise ConfigError(f"task {task.name!r} has no scripted expert to intervene; "
                              f"give train_run an intervener of your own")
        self.expert = task.expert()
        self.episodes, self.share, self.after = int(episodes), float(share), int(after)
        self.seed = list(np.atleast_1d(seed))
        self.active = False

    def begin(self, env: gym.Env, episode: int) -> None:
        rng = np.random.default_rng([*self.seed, episode])
        self.active = episode < self.episodes and rng.random() < self.share
        if self.active:
            self.expert.reset(env.unwrapped, rng)

    def act(self, env: gym.Env, obs: Any, t: int) -> np.ndarray | None:
        if not self.active or t < self.after:
            return None
        return np.asarray(self.expert.act(env.unwrapped, obs), np.float32)


class Intervene(gym.Wrapper):
    """Steps the env with the intervener's action where it takes over (see the module
    docstring). ``episode`` counts the resets; :meth:`skip_episodes` sets it on resume."""

    def __init__(self, env: gym.Env, intervener: Intervener) -> None:
        super().__init__(env)
        self.intervener = intervener
        self.episode, self.t = 0, 0
        self._obs: Any = None

    def skip_episodes(self, n: int) -> None:
        """The next reset starts episode ``n`` (a resumed run's)."""
        self.episode = int(n)

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        self.intervener.begin(self.env, self.episode)
        self.episode, self.t, self._obs = self.episode + 1, 0, obs
        return obs, info

    def step(self, action: Any) -> Any:
        taken = self.intervener.act(self.env, self._obs, self.t)
        if taken is not None:  # into the box, as SB3 clips the policy's own actions
            space: Any = self.action_space
            action = taken = np.clip(np.asarray(taken, np.float32), space.low, space.high)
        obs, reward, terminated, truncated, info = self.env.step(action)
        if taken is not None:
            info = {**info, "intervention": np.asarray(taken, np.float32)}
        self.t, self._obs = self.t + 1, obs
        return obs, reward, terminated, truncated, info


def scripted_interveners(task: Task, params: dict[str, Any], seed: int,
                         n_envs: int) -> list[Intervener] | None:
    """One :class:`ScriptedIntervener` per env from a run's ``intervene_*`` keys, or
    ``None`` when ``intervene_episodes`` is 0."""
    episodes = int(params.get("intervene_episodes", 0))
    if not episodes:
        return None
    return [ScriptedIntervener(task, episodes, float(params.get("intervene_share", 1.0)),
                               int(params.get("intervene_after", 0)), seed=[seed, i])
            for i in range(n_envs)]
