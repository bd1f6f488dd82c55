"""Rewards: oracle and visual reward functions and the wrappers that apply them."""

from visreward.rewards.base import (
    CONTROL_REWARDS,
    HEAD_INFO_KEYS,
    PAPER_REWARDS,
    REWARDS,
    FrameClassifier,
    RewardSpec,
    RewardTransform,
    get_reward,
    head_outputs,
    reward_order,
    reward_specs,
)
from visreward.rewards.wrappers import TaskEnv, VecVisualReward, VisualReward, oracle_info

__all__ = [
    "CONTROL_REWARDS",
    "HEAD_INFO_KEYS",
    "PAPER_REWARDS",
    "REWARDS",
    "FrameClassifier",
    "RewardSpec",
    "RewardTransform",
    "TaskEnv",
    "VecVisualReward",
    "VisualReward",
    "get_reward",
    "head_outputs",
    "oracle_info",
    "reward_order",
    "reward_specs",
]
