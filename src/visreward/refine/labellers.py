"""Who answers a ``query`` refinement's questions: "is this frame a success?"

A labeller gets the frames the policy saw (N, H, W, 3) uint8 and the ``info`` of each
frame's step, and returns one decision per frame. In simulation :class:`OracleLabeller`
answers from the task's own success test; a person answering from the pictures alone is a
class with the same method (register it in :data:`LABELLERS`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from visreward.registry import Registry


class Labeller(Protocol):
    def label(self, frames: np.ndarray, infos: Sequence[Mapping[str, Any]]) -> np.ndarray:
        """frames (N, H, W, 3) uint8 and their steps' infos -> (N,) bool success labels."""
        ...


class OracleLabeller:
    """The simulator's ground truth (``info["oracle_success"]``): labels in simulation."""

    name = "oracle"

    def label(self, frames: np.ndarray, infos: Sequence[Mapping[str, Any]]) -> np.ndarray:
        if len(infos) != len(frames):
            raise ValueError(f"{len(frames)} frames but {len(infos)} infos")
        return np.asarray([bool(i["oracle_success"]) for i in infos], dtype=bool)


LABELLERS: Registry[type] = Registry("labeller")
LABELLERS.register("oracle", OracleLabeller)
