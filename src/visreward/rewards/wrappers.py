"""Reward wrappers following the host APIs exactly.

* :class:`TaskEnv` (Gymnasium wrapper) puts the oracle measure, the oracle rewards and the
  oracle success into ``info`` after every step, returns the chosen oracle reward, and for
  visual rewards renders the frame after the step into ``info["frame"]``, *inside* the env,
  so a vector env's auto-reset cannot replace a terminal step's frame with the next
  episode's first one.
* :class:`VisualReward` (Gymnasium wrapper) scores one env's frames with a classifier.
* :class:`VecVisualReward` (SB3 ``VecEnvWrapper``) scores all envs' frames in one batched
  forward per vector step and keeps the oracle reward in each ``info``.

Both visual wrappers put every head of the classifier into ``info`` (one forward gives all):
``success_prob`` is always P(success) from the success head, ``progress`` the progress
head's output where the classifier has one (keys: :data:`~visreward.rewards.base.HEAD_INFO_KEYS`).
The reward is the :class:`~visreward.rewards.RewardSpec`'s transform of the head it reads, at
the classifier's own success threshold.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from visreward.rewards.base import (
    HEAD_INFO_KEYS,
    FrameClassifier,
    RewardSpec,
    get_reward,
    head_outputs,
)
from visreward.tasks import Task
from visreward.tasks.rendering import render_rgb

FRAME_KEY = "frame"


def oracle_info(task: Task, measure: float) -> dict[str, Any]:
    """The oracle's fields of a state with oracle ``measure``: its measure, dense and
    sparse rewards and success (what :class:`TaskEnv` puts into each step's ``info``; an
    oracle reward's ``info_key`` names one of them)."""
    m = float(measure)
    return {"oracle_measure": m, "oracle_dense": task.dense_reward(m),
            "oracle_sparse": task.sparse_reward(m), "oracle_success": task.success(m)}


class TaskEnv(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Oracle information in ``info`` and the frame after the step (for visual rewards).

    ``info`` gains ``oracle_measure``, ``oracle_dense``, ``oracle_sparse`` and
    ``oracle_success``; the step's reward is the oracle reward named by ``reward`` (for a
    visual reward a placeholder 0.0 that :class:`VisualReward` or :class:`VecVisualReward`
    replaces).
    """

    def __init__(self, env: gym.Env, task: Task, reward: str | RewardSpec = "dense") -> None:
        gym.utils.RecordConstructorArgs.__init__(self, task=task, reward=reward)
        gym.Wrapper.__init__(self, env)
        self.task = task
        self.spec_reward = get_reward(reward) if isinstance(reward, str) else reward

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, _, terminated, truncated, info = self.env.step(action)
        info = {**info, **oracle_info(self.task, self.task.measure(self.env))}
        if self.spec_reward.visual:
            info[FRAME_KEY] = render_rgb(self.env)
            reward = 0.0
        else:
            reward = self.spec_reward.step_reward(info)
        return obs, reward, terminated, truncated, info


class VisualReward(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Replace the reward of a :class:`TaskEnv` by a visual reward of its frame."""

    def __init__(
        self, env: gym.Env, classifier: FrameClassifier, reward: str | RewardSpec = "visual-dense"
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, classifier=classifier, reward=reward)
        gym.Wrapper.__init__(self, env)
        self.classifier = classifier
        self.spec_reward = get_reward(reward) if isinstance(reward, str) else reward
        if not self.spec_reward.visual:
            raise ValueError(f"reward {self.spec_reward.name!r} is not visual")

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, _, terminated, truncated, info = self.env.step(action)
        frame = info.pop(FRAME_KEY, None)
        if frame is None:
            raise RuntimeError("VisualReward needs a TaskEnv with a visual reward beneath it")
        heads = head_outputs(self.classifier, frame[None])
        reward = float(self.spec_reward.reward_of(heads, self.classifier.threshold)[0])
        for head, out in heads.items():
            info[HEAD_INFO_KEYS[head]] = float(out[0])
        return obs, reward, terminated, truncated, info


class VecVisualReward(VecEnvWrapper):
    """Visual reward for every env of a ``VecEnv`` with one batched classifier forward.

    The envs beneath must be :class:`TaskEnv` with a visual reward (they put their frame
    into ``info``). Each ``info`` keeps the oracle fields and gains ``success_prob`` (and
    ``progress`` where the classifier has a progress head); with ``keep_frames`` it keeps
    its frame too (a ``query`` refinement picks frames for its labeller from them).

    The ``Monitor`` inside each env sums the envs' placeholder rewards (0.0); at an episode's
    end its ``info["episode"]["r"]`` is replaced by the episode's visual return, so SB3's
    ``rollout/ep_rew_mean`` shows the reward the agent is trained on.
    """

    def __init__(
        self,
        venv: VecEnv,
        classifier: FrameClassifier,
        reward: str | RewardSpec = "visual-dense",
        keep_frames: bool = False,
    ) -> None:
        super().__init__(venv)
        self.classifier = classifier
        self.keep_frames = keep_frames
        self.spec_reward = get_reward(reward) if isinstance(reward, str) else reward
        if not self.spec_reward.visual:
            raise ValueError(f"reward {self.spec_reward.name!r} is not visual")
        self._returns = np.zeros(self.num_envs, dtype=np.float64)

    def reset(self) -> Any:
        self._returns[:] = 0.0
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, _, dones, infos = self.venv.step_wait()
        keep = self.keep_frames
        try:
            frames = np.stack([info[FRAME_KEY] if keep else info.pop(FRAME_KEY) for info in infos])
        except KeyError:
            raise RuntimeError(
                "VecVisualReward needs TaskEnv(..., reward=<visual>) inside every env"
            ) from None
        heads = head_outputs(self.classifier, frames)
        rewards = self.spec_reward.reward_of(heads, self.classifier.threshold)
        for head, out in heads.items():
            key = HEAD_INFO_KEYS[head]
            for info, v in zip(infos, out, strict=True):
                info[key] = float(v)
        self._returns += rewards
        for i in np.flatnonzero(dones):
            if "episode" in infos[i]:
                infos[i]["episode"] = {**infos[i]["episode"], "r": float(self._returns[i])}
            self._returns[i] = 0.0
        return obs, rewards, dones, infos
