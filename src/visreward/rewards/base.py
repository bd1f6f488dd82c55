"""Reward functions: the oracle rewards of the paper's Table 1 and the visual rewards.

Each :class:`RewardSpec` carries its own behaviour: an oracle reward names the ``info``
field of :class:`~visreward.rewards.TaskEnv` that holds it (computed by the task), a visual
reward the classifier head it reads and a transform of that head's output and the
classifier's success threshold (stored in its checkpoint):

* ``visual-dense``  = 2P - 1                       (paper, Section III-B)
* ``visual-sparse`` = 0 if P >= threshold else -1  (paper, Section III-B, threshold 0.5)
* ``visual-progress`` = the T-CNN's progress head, clipped to [0, 1], minus 1: a shaped
  reward that is beyond the paper.
* ``constant`` = -1 on every step: a control, not a reward to learn from. It reads no
  classifier output and no oracle field, so a run trained on it learns from whatever else
  the recipe holds (demonstrations, a BC term, a cloned actor) and nothing from the reward
  (SQIL's constant-reward baseline, Reddy et al. 2020, in the -1 form of the sparse
  rewards). A reward that does no better than ``constant`` taught nothing.
* ``visual-logit`` = (logit P - logit threshold), clipped to [-L, L], over L (L =
  :data:`LOGIT_CLIP`): VICE's reward (Fu et al. 2018 reward the policy with the classifier's
  log-odds), bounded to [-1, 1] like 2P - 1 and >= 0 exactly where visual-sparse is 0.
  Beyond the paper: where P saturates (1e-4 far from the goal, 1e-2 near it), 2P - 1 is -1
  at both and teaches nothing; the log-odds keep the classifier's grading.

A new reward registers a spec with its transform:

>>> spec = RewardSpec("visual-half", True, transform=lambda out, thr: out / 2)
>>> spec.reward(np.array([0.5, 1.0]), threshold=0.5).tolist()
[0.25, 0.5]
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from visreward.registry import Registry

HEAD_INFO_KEYS: Mapping[str, str] = {"success": "success_prob", "progress": "progress"}
"""Classifier head -> the ``info`` key the visual wrappers put its output under (per step)."""

RewardTransform = Callable[[np.ndarray, float], np.ndarray]
"""(head output (N,) float32, success threshold) -> reward (N,) float32."""


class FrameClassifier(Protocol):
    """What a visual reward needs from a classifier (``SuccessClassifier`` fits)."""

    @property
    def threshold(self) -> float:
        """The success cut on P(success), stored with the classifier."""
        ...

    def predict(self, frames: np.ndarray) -> np.ndarray:
        """(N, H, W, 3) uint8 -> (N,) float32 success probabilities."""
        ...

    def predict_progress(self, frames: np.ndarray) -> np.ndarray:
        """(N, H, W, 3) uint8 -> (N,) float32 predicted task progress."""
        ...

    def predict_heads(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Both heads in one forward: (N, H, W, 3) uint8 -> (success probabilities (N,),
        progress (N,) or ``None`` without a progress head), float32."""
        ...


def head_outputs(clf: FrameClassifier, frames: np.ndarray) -> dict[str, np.ndarray]:
    """Every head of ``clf`` on ``frames`` (N, H, W, 3) uint8, from one batched forward:
    ``{"success": (N,) float32, "progress": (N,) float32}`` (no ``"progress"`` when the
    classifier has no progress head)."""
    prob, prog = clf.predict_heads(frames)
    out = {"success": np.asarray(prob, dtype=np.float32)}
    if prog is not None:
        out["progress"] = np.asarray(prog, dtype=np.float32)
    return out


def _visual_dense(p: np.ndarray, threshold: float) -> np.ndarray:
    return 2.0 * p - 1.0


def _visual_sparse(p: np.ndarray, threshold: float) -> np.ndarray:
    return np.where(p >= threshold, 0.0, -1.0)


LOGIT_CLIP = 10.0
"""``visual-logit``'s bound L on the centred log-odds: P from about 4.5e-5 to 1 - 4.5e-5
(at threshold 0.5) is graded, beyond that the reward is -1 or 1."""


def _logit(p: np.ndarray | np.floating[Any] | float) -> np.ndarray:
    q = np.clip(np.asarray(p, dtype=np.float64), 1e-30, 1.0 - 1e-16)
    return np.asarray(np.log(q) - np.log1p(-q))


def _visual_logit(p: np.ndarray, threshold: float) -> np.ndarray:
    # the threshold at P's float32 precision, so the cut is visual-sparse's p >= threshold
    z = _logit(p) - _logit(np.float32(threshold))
    return np.clip(z, -LOGIT_CLIP, LOGIT_CLIP) / LOGIT_CLIP


def _visual_progress(progress: np.ndarray, threshold: float) -> np.ndarray:
    return np.clip(progress, 0.0, 1.0) - 1.0


@dataclass(frozen=True)
class RewardSpec:
    """A named reward. Oracle rewards use the task's measure; visual ones a classifier.

    Attributes:
        name: registry key.
        visual: whether it needs frames and a classifier.
        head: for visual rewards, the classifier output used: "success" or "progress".
        description: one line for docs and ``--help``.
        transform: for visual rewards, (head output (N,) float32, the classifier's success
            threshold) -> reward (N,); ``None`` for oracle rewards.
        info_key: for oracle rewards, the :class:`~visreward.rewards.TaskEnv` ``info`` field
            holding the reward of the step; ``""`` for visual rewards and constant ones.
        constant: a control reward's value on every step (``None`` for the others): it
            reads neither a classifier nor an oracle field.
    """

    name: str
    visual: bool
    head: str = "success"
    description: str = ""
    transform: RewardTransform | None = None
    info_key: str = ""
    constant: float | None = None

    def __post_init__(self) -> None:
        if self.head not in HEAD_INFO_KEYS:
            raise ValueError(
                f"reward {self.name!r}: head must be one of "
                f"{sorted(HEAD_INFO_KEYS)}, got {self.head!r}"
            )
        if self.visual and (self.transform is None or self.info_key):
            raise ValueError(f"visual reward {self.name!r} needs a transform and no info_key")
        if self.visual and self.constant is not None:
            raise ValueError(f"visual reward {self.name!r} cannot be a constant")
        if not self.visual and (self.transform is not None
                                or bool(self.info_key) == (self.constant is not None)):
            raise ValueError(f"reward {self.name!r} that is not visual needs an info_key (an "
                             f"oracle reward) or a constant (a control), one of them, and no "
                             f"transform")

    @property
    def oracle(self) -> bool:
        """Whether it reads the simulator's oracle fields (not visual, not a constant)."""
        return not self.visual and self.constant is None

    def step_reward(self, info: Mapping[str, Any]) -> float:
        """The reward of a step whose :class:`~visreward.rewards.TaskEnv` ``info`` is
        ``info`` (oracle and constant rewards; a visual reward needs its classifier)."""
        if self.visual:
            raise ValueError(f"reward {self.name!r} is visual: score its frames instead")
        return float(self.constant) if self.constant is not None else float(info[self.info_key])

    @property
    def head_info_key(self) -> str:
        """The ``info`` key of the classifier output this (visual) reward reads."""
        return HEAD_INFO_KEYS[self.head]

    def reward(self, output: np.ndarray, threshold: float) -> np.ndarray:
        """Visual reward (N,) float32 from the outputs (N,) of this reward's head."""
        if self.transform is None:
            raise ValueError(f"reward {self.name!r} is not a visual reward")
        out = np.asarray(output, dtype=np.float32)
        return np.asarray(self.transform(out, float(threshold)), dtype=np.float32)

    def reward_of(self, heads: Mapping[str, np.ndarray], threshold: float) -> np.ndarray:
        """Visual reward (N,) float32 from :func:`head_outputs`; ``ValueError`` when the
        classifier lacks this reward's head."""
        if self.head not in heads:
            raise ValueError(
                f"reward {self.name!r} reads the classifier's {self.head} head, "
                f"which this classifier lacks"
            )
        return self.reward(heads[self.head], threshold)


REWARDS: Registry[RewardSpec] = Registry("reward")
_BUILTIN_SPECS = (
    RewardSpec("dense", False, description="oracle: -measure (Table 1)", info_key="oracle_dense"),
    RewardSpec(
        "sparse",
        False,
        description="oracle: 0 on success, -1 otherwise (Table 1)",
        info_key="oracle_sparse",
    ),
    RewardSpec(
        "visual-dense",
        True,
        description="2P - 1 from the success classifier",
        transform=_visual_dense,
    ),
    RewardSpec(
        "visual-sparse",
        True,
        description="0 if P >= the classifier's threshold else -1",
        transform=_visual_sparse,
    ),
    RewardSpec(
        "constant",
        False,
        description="control: -1 on every step, whatever the state (no signal)",
        constant=-1.0,
    ),
    RewardSpec(
        "visual-progress",
        True,
        head="progress",
        description="T-CNN progress head - 1 (beyond the paper)",
        transform=_visual_progress,
    ),
    RewardSpec(
        "visual-logit",
        True,
        description="log-odds of P (VICE's reward), centred on the threshold, "
        "clipped to [-10, 10], / 10 (beyond the paper)",
        transform=_visual_logit,
    ),
)
for _spec in _BUILTIN_SPECS:
    REWARDS.register(_spec.name, _spec)
BUILTIN_REWARDS: tuple[str, ...] = tuple(s.name for s in _BUILTIN_SPECS)

PAPER_REWARDS = ("dense", "sparse", "visual-dense", "visual-sparse")
CONTROL_REWARDS = ("constant",)
"""Rewards that carry no signal: the controls a reward's effect is measured against."""


def reward_order() -> tuple[str, ...]:
    """Every registered reward: the built-in ones in the order above (the paper's first),
    then any a plugin registered, by name. Tables and plots list rewards in this order."""
    extra = sorted(set(REWARDS.names()) - set(BUILTIN_REWARDS))
    return BUILTIN_REWARDS + tuple(extra)


def get_reward(name: str) -> RewardSpec:
    return REWARDS.get(name)


def reward_specs() -> list[RewardSpec]:
    """Every registered reward, in name order."""
    return [REWARDS.get(n) for n in REWARDS.names()]
