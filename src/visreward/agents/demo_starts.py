"""Training episodes that start from demonstration states, beyond the paper.

Nair et al. (2018, "Overcoming exploration in reinforcement learning with demonstrations")
reset some training episodes to states of the demonstrations, so that a sparse reward is met
by the learner's own actions from states it cannot yet reach from the task's start. Here a
start is made without writing the simulator's state: the env is reset with a demonstration's
seed and the first ``k`` of its recorded actions are replayed (MuJoCo is deterministic), and
the replayed observation is checked against the recorded one. The replay runs below the
reward wrappers and inside the episode's time limit, so the learner acts for the episode's
remaining steps and no replayed step reaches the replay buffer, the reward or the monitor.
The demonstrations give the learner states, not actions: nothing is cloned.

Hyperparameter keys (visreward's own; runs with ``demo_ratio`` > 0, whose demonstrations
give the starts: their successful episodes of the run's ``demo_kinds``):
``demo_start_share`` (the chance that a training episode starts from a demonstration state,
drawn per episode from the run's seed and the episode's index; 0, the default, is off) and
``demo_start_latest`` (the latest step a start is replayed to, drawn uniformly from 1 to
it; default the episode's length less the success window) and ``demo_start_fade`` (a
reverse curriculum after Florensa et al. 2017: the share falls linearly from
``demo_start_share`` at each env's first episode to 0 at its episode N, so that late in
training the learner practises from the task's own start; 0, the default, keeps the share
fixed). The learning curve's and the test episodes always start from the task's own reset.
A resumed run draws on (and fades on) from an episode index estimated from its steps
(full-length episodes), not the one it stopped at.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from visreward.errors import ConfigError, VisrewardError
from visreward.tasks.base import SUCCESS_WINDOW, Task, flat_obs

START_KEYS = ("demo_start_share", "demo_start_latest", "demo_start_fade")
"""The keys of the demonstration starts."""


class ReplayMismatch(VisrewardError):
    """A replayed demonstration did not reach the state it recorded (another simulator
    version, or a task whose reset does not follow its seed)."""


@dataclass(frozen=True)
class StartPath:
    """One successful demonstration, replayable: its seed, its actions and the flat
    observation after each of them."""

    seed: int
    actions: np.ndarray
    states: np.ndarray


def start_paths(episodes: Sequence[Any]) -> tuple[StartPath, ...]:
    """The replayable paths of ``episodes`` (:class:`~visreward.demos.dataset.Episode`):
    the successful ones with a seed, states and actions."""
    return tuple(StartPath(int(e.seed), np.asarray(e.actions, np.float32),
                           np.asarray(e.states, np.float64))
                 for e in episodes
                 if e.episode_success and e.seed >= 0 and e.states is not None
                 and e.actions is not None)


def start_settings(params: dict[str, Any], task: Task) -> tuple[float, int, int]:
    """``(share, latest, fade)`` from a run's keys, each refused unless in range."""
    share = params.get("demo_start_share", 0.0)
    if not isinstance(share, (int, float)) or isinstance(share, bool) or not 0 <= share <= 1:
        raise ConfigError(f"demo_start_share must be a number in [0, 1], got {share!r}")
    placed = [k for k in ("demo_start_latest", "demo_start_fade") if k in params]
    if not share and placed:
        raise ConfigError(f"{placed[0]} places the demonstration starts, and "
                          f"demo_start_share is 0 (none): set demo_start_share > 0 or drop it")
    top = task.episode_steps - 1
    latest = params.get("demo_start_latest", task.episode_steps - SUCCESS_WINDOW)
    if not isinstance(latest, int) or isinstance(latest, bool) or not 1 <= latest <= top:
        raise ConfigError(f"demo_start_latest must be an integer step in [1, {top}] "
                          f"(task {task.name!r} runs {task.episode_steps} steps), "
                          f"got {latest!r}")
    fade = params.get("demo_start_fade", 0)
    if not isinstance(fade, int) or isinstance(fade, bool) or fade < 0:
        raise ConfigError(f"demo_start_fade must be a whole number of episodes >= 0 (0: the "
                          f"share stays fixed), got {fade!r}")
    return float(share), latest, fade


def replay(env: gym.Env, path: StartPath, k: int) -> tuple[Any, dict[str, Any]]:
    """Reset ``env`` with ``path``'s seed and take its first ``k`` actions; the env's own
    random stream is put back, so its next reset draws as if this one had not happened.
    :class:`ReplayMismatch` where the observation is not the one recorded."""
    base: Any = env.unwrapped
    own = base.np_random
    obs, info = env.reset(seed=path.seed)
    base.np_random = own
    for action in path.actions[:k]:
        obs, _r, _term, _trunc, info = env.step(action)
    want = path.states[k - 1]
    got = flat_obs(env, obs)
    if got.shape != want.shape or not np.allclose(got, want, rtol=0, atol=1e-6):
        worst = float(np.max(np.abs(got - want))) if got.shape == want.shape else np.inf
        raise ReplayMismatch(f"replaying demonstration seed {path.seed} to step {k} reached "
                             f"another state than recorded (max difference {worst:.3g}): "
                             f"its simulator or task differs from this one's")
    return obs, info


def check_starts(task: Task, paths: Sequence[StartPath]) -> None:
    """Before any work: the run has paths, and the first replays to its end as recorded."""
    if not paths:
        raise ConfigError("demo_start_share needs successful demonstrations with seeds, "
                          "states and actions; the run's demonstrations hold none")
    env = task.make_env(render=False)
    try:
        replay(env, paths[0], len(paths[0].actions))
    finally:
        env.close()


class DemoStarts(gym.Wrapper):
    """Starts a share of the episodes from demonstration states (the module docstring).
    Every reset first makes the task's own reset (so the env's random stream does not
    depend on the draws), then, where drawn, replays a path to a step drawn from 1 to
    ``latest``; ``info["demo_start"]`` is that step (0 for the task's own start). With
    ``fade`` N > 0 the share falls linearly to 0 at episode N."""

    def __init__(self, env: gym.Env, paths: Sequence[StartPath], share: float, latest: int,
                 seed: int | list[int] = 0, fade: int = 0) -> None:
        super().__init__(env)
        self.paths, self.share, self.latest = tuple(paths), float(share), int(latest)
        self.seed, self.fade = list(np.atleast_1d(seed)), int(fade)
        self.episode = 0

    def share_at(self, episode: int) -> float:
        """The chance that episode ``episode`` starts from a demonstration state."""
        if not self.fade:
            return self.share
        return self.share * max(0.0, 1.0 - episode / self.fade)

    def skip_start_draws(self, n: int) -> None:
        """The next reset draws as episode ``n`` (a resumed run's)."""
        self.episode = int(n)

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        rng = np.random.default_rng([*self.seed, self.episode])
        share = self.share_at(self.episode)
        self.episode += 1
        if rng.random() >= share:
            return obs, {**info, "demo_start": 0}
        path = self.paths[int(rng.integers(len(self.paths)))]
        k = int(rng.integers(1, min(self.latest, len(path.actions)) + 1))
        obs, info = replay(self.env, path, k)
        return obs, {**info, "demo_start": k}
