"""Rewards: oracle and visual reward functions and the wrappers that apply them."""

from visreward.rewards.base import PAPER_REWARDS, REWARDS, FrameClassifier, RewardSpec, get_reward
from visreward.rewards.wrappers import TaskEnv, VecVisualReward, VisualReward

__all__ = [
    "PAPER_REWARDS",
    "REWARDS",
    "FrameClassifier",
    "RewardSpec",
    "TaskEnv",
    "VecVisualReward",
    "VisualReward",
    "get_reward",
]
