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
        views: when given, the frame is these cameras' pictures stacked from top to bottom
            (each as wide as the frame, their heights adding up to its height), so that one
            frame shows the scene from several sides; the camera's own pose is then the
            first view's. Build one with :meth:`stacked`.
        track: when given, the name of a MuJoCo site (or else body) that the camera
            follows: before each frame, ``lookat`` is set to its current position (e.g. a
            goal marker that moves every episode), so the camera keeps its distance and
            direction to it.
            ``lookat`` is then only the pose before the first frame.
    """

    distance: float
    azimuth: float
    elevation: float
    lookat: tuple[float, float, float]
    name: str = "custom"
    width: int = IMAGE_SIZE
    height: int = IMAGE_SIZE
    views: tuple[CameraSpec, ...] = ()
    track: str | None = None

    def __post_init__(self) -> None:
        if self.distance <= 0:
            raise ValueError(f"camera distance must be > 0, got {self.distance}")
        if not -90.0 <= self.elevation <= 90.0:
            raise ValueError(f"camera elevation must be in [-90, 90], got {self.elevation}")
        if len(self.lookat) != 3:
            raise ValueError(f"camera lookat must be (x, y, z), got {self.lookat}")
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if self.track is not None and not self.track:
            raise ValueError("camera track must name a MuJoCo site or body, got ''")
        if self.views:
            if self.track is not None:
                raise ValueError("a stacked camera cannot track a site or body; its views can")
            if any(v.views for v in self.views):
                raise ValueError("a view of a stacked camera cannot be stacked itself")
            widths = {v.width for v in self.views}
            heights = sum(v.height for v in self.views)
            if widths != {self.width} or heights != self.height:
                raise ValueError(
                    f"stacked views must be {self.width} px wide with heights adding up to "
                    f"{self.height}, got widths {sorted(widths)} and heights "
                    f"{[v.height for v in self.views]}"
                )

    @classmethod
    def stacked(cls, name: str, *views: CameraSpec) -> CameraSpec:
        """A camera whose frame is ``views`` stacked from top to bottom.

        >>> a = CameraSpec(0.5, 90.0, -15.0, (0.0, 0.0, 0.0), "side", height=80)
        >>> b = CameraSpec(0.5, 0.0, -15.0, (0.0, 0.0, 0.0), "front", height=80)
        >>> cam = CameraSpec.stacked("two", a, b)
        >>> (cam.width, cam.height, [v.name for v in cam.views])
        (160, 160, ['side', 'front'])
        >>> CameraSpec.from_dict(cam.to_dict()) == cam
        True
        """
        if not views:
            raise ValueError("a stacked camera needs at least one view")
        first = views[0]
        return cls(first.distance, first.azimuth, first.elevation, first.lookat, name,
                   width=first.width, height=sum(v.height for v in views), views=tuple(views))

    @property
    def tracks(self) -> bool:
        """Whether this camera, or one of its views, follows a site or body."""
        return self.track is not None or any(v.track is not None for v in self.views)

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
        """As recorded with datasets and classifiers; ``views`` only when stacked, so the
        records of single-view cameras are as they were before views existed (and ``track``
        only when set, for the same reason)."""
        d = asdict(self)
        d["lookat"] = list(self.lookat)
        d.pop("views")
        if d["track"] is None:
            d.pop("track")
        if self.views:
            d["views"] = [v.to_dict() for v in self.views]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CameraSpec:
        d = dict(d)
        d["lookat"] = tuple(float(v) for v in d["lookat"])
        d["views"] = tuple(cls.from_dict(v) for v in d.get("views", ()))
        return cls(**d)
