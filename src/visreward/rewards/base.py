"""Reward functions: the oracle rewards of the paper's Table 1 and the visual rewards.

Visual rewards read a success classifier's probability P for the frame *after* the step:

* ``visual-dense``  = 2P - 1                 (paper, Section III-B)
* ``visual-sparse`` = 0 if P >= 0.5 else -1  (paper, Section III-B)
* ``visual-progress`` = the T-CNN's progress head, in [0, 1], minus 1: a shaped reward that
  is beyond the paper.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from visreward.registry import Registry


class FrameClassifier(Protocol):
    """What a visual reward needs from a classifier (``SuccessClassifier`` fits)."""

    def predict(self, frames: np.ndarray) -> np.ndarray:
        """(N, H, W, 3) uint8 -> (N,) float32 success probabilities."""
        ...

    def predict_progress(self, frames: np.ndarray) -> np.ndarray:
        """(N, H, W, 3) uint8 -> (N,) float32 predicted task progress."""
        ...


@dataclass(frozen=True)
class RewardSpec:
    """A named reward. Oracle rewards use the task's measure; visual ones a classifier.

    Attributes:
        name: registry key.
        visual: whether it needs frames and a classifier.
        head: for visual rewards, the classifier output used: "success" or "progress".
        description: one line for docs and ``--help``.
    """

    name: str
    visual: bool
    head: str = "success"
    description: str = ""

    def from_probability(self, p: np.ndarray) -> np.ndarray:
        """Visual reward (N,) float32 from classifier outputs (N,)."""
        p = np.asarray(p, dtype=np.float32)
        if self.name == "visual-dense":
            return 2.0 * p - 1.0
        if self.name == "visual-sparse":
            return np.where(p >= 0.5, 0.0, -1.0).astype(np.float32)
        if self.name == "visual-progress":
            return np.clip(p, 0.0, 1.0) - 1.0
        raise ValueError(f"reward {self.name!r} is not a visual reward")

    def classify(self, clf: FrameClassifier, frames: np.ndarray) -> np.ndarray:
        """The classifier output this reward reads: P(success) or predicted progress."""
        if self.head == "progress":
            return clf.predict_progress(frames)
        return clf.predict(frames)


REWARDS: Registry[RewardSpec] = Registry("reward")
for _spec in (
    RewardSpec("dense", False, description="oracle: -measure (Table 1)"),
    RewardSpec("sparse", False, description="oracle: 0 on success, -1 otherwise (Table 1)"),
    RewardSpec("visual-dense", True, description="2P - 1 from the success classifier"),
    RewardSpec("visual-sparse", True, description="0 if P >= 0.5 else -1"),
    RewardSpec(
        "visual-progress",
        True,
        head="progress",
        description="T-CNN progress head - 1 (beyond the paper)",
    ),
):
    REWARDS.register(_spec.name, _spec)

PAPER_REWARDS = ("dense", "sparse", "visual-dense", "visual-sparse")


def get_reward(name: str) -> RewardSpec:
    return REWARDS.get(name)
