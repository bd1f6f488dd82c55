"""Camera specifications: part of a task, recorded with every dataset and classifier."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

IMAGE_SIZE = 160
"""Frames are (IMAGE_SIZE, IMAGE_SIZE, 3) uint8, rendered at this size (no resize)."""


@dataclass(frozen=True)
class CameraSpec:
    """A free MuJoCo camera looking at ``lookat`` (the paper's 160x160 RGB view).

    Attributes:
        distance: metres from ``lookat``.
        azimuth: degrees around the vertical axis.
        elevation: degrees; -90 looks straight down.
        lookat: (x, y, z) point the camera looks at, world frame.
        name: a short label, stored with datasets and checkpoints.
        width, height: image size in pixels (160 by default, as in the paper).
    """

    distance: float
    azimuth: float
    elevation: float
    lookat: tuple[float, float, float]
    name: str = "custom"
    width: int = IMAGE_SIZE
    height: int = IMAGE_SIZE

    def __post_init__(self) -> None:
        if self.distance <= 0:
            raise ValueError(f"camera distance must be > 0, got {self.distance}")
        if not -90.0 <= self.elevation <= 90.0:
            raise ValueError(f"camera elevation must be in [-90, 90], got {self.elevation}")
        if len(self.lookat) != 3:
            raise ValueError(f"camera lookat must be (x, y, z), got {self.lookat}")
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")

    def mujoco_config(self) -> dict[str, Any]:
        """The ``default_camera_config`` dict that Gymnasium's MuJoCo envs accept."""
        import numpy as np

        return {
            "type": 0,  # mjCAMERA_FREE
            "trackbodyid": -1,
            "distance": float(self.distance),
            "azimuth": float(self.azimuth),
            "elevation": float(self.elevation),
            "lookat": np.asarray(self.lookat, dtype=np.float64),
        }

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["lookat"] = list(self.lookat)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CameraSpec:
        d = dict(d)
        d["lookat"] = tuple(float(v) for v in d["lookat"])
        return cls(**d)
