"""How each visual reward grades frames by their distance to the goal.

    .venv/bin/python experiments/reward_grading.py --task fetch-reach \
        --classifier runs/clf/fetch-reach-tcnn.pt --episodes 20

Records ``--episodes`` slow, noisy approaches (the scripted expert's action times a random
factor in [0, 0.4], plus Gaussian noise of a random scale in [0, 0.5]), so their frames
cover every distance from the start's to the goal, scores the frames with the classifier,
and prints per band of the oracle measure (multiples of the success threshold) the frames'
mean P and the mean of every visual reward on the success head. A reward teaches an agent
to approach only where its mean rises band by band toward the goal by more than the noise
of the critic; the last line gives Spearman's rank correlation of P with -measure on the
failure frames (the same for every monotone transform of P).
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

from visreward.classifiers import SuccessClassifier
from visreward.demos.collect import record_episode
from visreward.rewards import get_reward, reward_specs
from visreward.tasks import Task, get_task


def rollout_frames(task: Task, seeds: Iterable[int],
                   policy_of: Callable[[int], Callable[[gym.Env, Any], np.ndarray]]
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(N, H, W, 3) uint8 frames and (N,) oracle measures of one episode per seed, each run
    by ``policy_of(seed)`` (called before its episode)."""
    env = task.make_env(render=True)
    frames, measures = [], []
    try:
        for s in seeds:
            ep = record_episode(task, env, s, policy=policy_of(s))
            frames.append(ep.frames)
            measures.append(ep.measures)
    finally:
        env.close()
    return np.concatenate(frames), np.concatenate(measures)


def approach_frames(task_name: str, episodes: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(N, H, W, 3) uint8 frames and (N,) oracle measures of slow, noisy expert approaches."""
    task = get_task(task_name)
    if task.expert is None:
        raise SystemExit(f"task {task_name!r} has no scripted expert")
    make_expert = task.expert
    rng = np.random.default_rng(seed)

    def policy_of(ep_seed: int) -> Callable[[gym.Env, Any], np.ndarray]:
        expert = make_expert()
        scale, noise = rng.uniform(0.0, 0.4), rng.uniform(0.0, 0.5)
        started = False

        def act(e: gym.Env, o: Any) -> np.ndarray:
            nonlocal started
            if not started:  # after record_episode's reset
                expert.reset(e.unwrapped, np.random.default_rng(ep_seed))
                started = True
            a = scale * expert.act(e.unwrapped, o) + noise * rng.standard_normal(
                e.action_space.shape)
            return np.clip(a, e.action_space.low, e.action_space.high)

        return act

    return rollout_frames(task, range(seed, seed + episodes), policy_of)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", required=True)
    p.add_argument("--classifier", required=True)
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=5000)
    args = p.parse_args()
    clf = SuccessClassifier.load(args.classifier)
    thr = get_task(args.task).threshold
    frames, dist = approach_frames(args.task, args.episodes, args.seed)
    prob = clf.predict(frames)
    rewards = [s.name for s in reward_specs() if s.visual and s.head == "success"]
    values = {r: get_reward(r).reward(prob, clf.threshold) for r in rewards}
    print(f"{args.task}: {len(prob)} frames of {args.episodes} approaches, threshold {thr} "
          f"(measure), classifier {args.classifier}")
    head = "| measure / threshold | frames | P | " + " | ".join(rewards) + " |"
    print(head)
    print("|" + "---|" * (3 + len(rewards)))
    edges = [0, 1, 2, 4, 8, 16, 32, np.inf]
    for lo, hi in itertools.pairwise(edges):
        m = (dist >= lo * thr) & (dist < hi * thr)
        if m.any():
            cells = " | ".join(f"{values[r][m].mean():.3f}" for r in rewards)
            print(f"| {lo}-{hi} | {m.sum()} | {prob[m].mean():.4f} | {cells} |")
    fail = dist >= thr
    rho = spearmanr(prob[fail], -dist[fail])[0]
    print(f"Spearman(P, -measure) on the {fail.sum()} failure frames: {rho:.3f}")


if __name__ == "__main__":
    main()
