"""The on-disk demonstration format (HDF5, laid out like robomimic's) and its validation.

Layout of a file (``FORMAT_NAME``, version ``FORMAT_VERSION``)::

    /                      attrs: format, format_version, task (JSON), created_by (JSON:
                           package versions, git commit), seed, config (JSON)
    /data                  attrs: total (frames), num_episodes
    /data/demo_0           attrs: seed, kind ("expert" | "random" | "noisy-expert"),
                                  success (episode-level), length (episode length)
        frames     (T, H, W, 3) uint8   RGB after each step (the state the step produced)
        success    (T,) bool            oracle success label per frame (measure < threshold)
        progress   (T,) float32         task progress t / (T - 1), the T-CNN's target
        measures   (T,) float64         oracle measure after each step
        states     (T, S) float64       flat observation after each step
        actions    (T, A) float32       action of each step
        dense      (T,) float32         oracle dense reward
        sparse     (T,) float32         oracle sparse reward

HDF5 was chosen over Minari because Minari stores observations per its space spec and has no
place for per-frame labels and progress beside image frames; HDF5 is readable by h5py,
robomimic-style loaders and ``h5dump`` alike.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from visreward.errors import DatasetError
from visreward.io import atomic_path

FORMAT_NAME = "visreward-demos"
FORMAT_VERSION = 1
EPISODE_KINDS = ("expert", "random", "noisy-expert")
_ARRAYS = ("frames", "success", "progress", "measures", "states", "actions", "dense", "sparse")


@dataclass(frozen=True)
class Episode:
    """One recorded episode of T steps (arrays as in the module docstring)."""

    frames: np.ndarray
    success: np.ndarray
    progress: np.ndarray
    measures: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    dense: np.ndarray
    sparse: np.ndarray
    seed: int
    kind: str = "expert"
    episode_success: bool = False
    episode_length: int = 0

    def __post_init__(self) -> None:
        t = len(self.frames)
        if self.frames.ndim != 4 or self.frames.shape[-1] != 3 or self.frames.dtype != np.uint8:
            raise DatasetError(
                f"episode frames must be (T, H, W, 3) uint8, got {self.frames.shape} "
                f"{self.frames.dtype}"
            )
        for name in _ARRAYS[1:]:
            arr = getattr(self, name)
            if len(arr) != t:
                raise DatasetError(f"episode {name} has {len(arr)} rows, frames have {t}")
        if self.kind not in EPISODE_KINDS:
            raise DatasetError(f"episode kind {self.kind!r} is not one of {EPISODE_KINDS}")

    def __len__(self) -> int:
        return len(self.frames)


@dataclass(frozen=True)
class FrameSet:
    """All frames of a dataset stacked for a classifier.

    Attributes:
        frames: (N, H, W, 3) uint8.
        success: (N,) bool labels.
        progress: (N,) float32 in [0, 1].
        episode: (N,) int64 index of the episode each frame came from.
    """

    frames: np.ndarray
    success: np.ndarray
    progress: np.ndarray
    episode: np.ndarray

    def __len__(self) -> int:
        return len(self.frames)

    def subset(self, mask: np.ndarray) -> FrameSet:
        return FrameSet(
            self.frames[mask], self.success[mask], self.progress[mask], self.episode[mask]
        )


@dataclass(frozen=True)
class DemoDataset:
    """Episodes of one task plus the metadata that identifies how they were made."""

    episodes: tuple[Episode, ...]
    task: dict[str, Any]
    seed: int
    created_by: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.episodes:
            raise DatasetError("a dataset needs at least one episode")
        shapes = {e.frames.shape[1:] for e in self.episodes}
        if len(shapes) != 1:
            raise DatasetError(f"all episodes must share one frame shape, got {sorted(shapes)}")

    @property
    def image_shape(self) -> tuple[int, ...]:
        return tuple(self.episodes[0].frames.shape[1:])

    @property
    def task_name(self) -> str:
        return str(self.task["name"])

    @property
    def camera(self) -> dict[str, Any] | None:
        return self.task.get("camera")

    def frame_set(self, kinds: Sequence[str] | None = None) -> FrameSet:
        """Stack the episodes (of the given kinds, default all) for classifier training."""
        eps = [(i, e) for i, e in enumerate(self.episodes) if kinds is None or e.kind in kinds]
        if not eps:
            raise DatasetError(f"no episodes of kinds {kinds} in this dataset")
        return FrameSet(
            frames=np.concatenate([e.frames for _, e in eps]),
            success=np.concatenate([e.success for _, e in eps]).astype(bool),
            progress=np.concatenate([e.progress for _, e in eps]).astype(np.float32),
            episode=np.concatenate([np.full(len(e), i, dtype=np.int64) for i, e in eps]),
        )

    def fingerprint(self) -> str:
        """A SHA-256 over the frames and labels: identifies the training data of a model."""
        import hashlib

        h = hashlib.sha256()
        for e in self.episodes:
            for name in ("frames", "success", "progress"):
                h.update(np.ascontiguousarray(getattr(e, name)).tobytes())
        return h.hexdigest()


def save_dataset(ds: DemoDataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    import h5py

    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise DatasetError(f"output folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise DatasetError(f"output folder {str(parent)!r} is not writable")
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT_NAME
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["task"] = json.dumps(ds.task)
        f.attrs["seed"] = ds.seed
        f.attrs["created_by"] = json.dumps(ds.created_by)
        f.attrs["config"] = json.dumps(ds.config)
        data = f.create_group("data")
        data.attrs["num_episodes"] = len(ds.episodes)
        data.attrs["total"] = sum(len(e) for e in ds.episodes)
        for i, e in enumerate(ds.episodes):
            g = data.create_group(f"demo_{i}")
            g.attrs["seed"] = e.seed
            g.attrs["kind"] = e.kind
            g.attrs["success"] = bool(e.episode_success)
            g.attrs["length"] = int(e.episode_length)
            for name in _ARRAYS:
                arr = getattr(e, name)
                comp = (
                    {"compression": "gzip", "compression_opts": 4} if name == "frames" else {}
                )
                g.create_dataset(name, data=arr, **comp)
    return path


def load_dataset(path: str | os.PathLike[str]) -> DemoDataset:
    """Read and validate a dataset; a missing, truncated, foreign or wrong-version file
    raises :class:`DatasetError` naming the problem."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"demonstration file {str(path)!r} does not exist")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise DatasetError(
            f"{str(path)!r} is not a readable HDF5 file (truncated or foreign?): {exc}"
        ) from None
    with f:
        fmt = f.attrs.get("format")
        if fmt != FORMAT_NAME:
            raise DatasetError(
                f"{str(path)!r} is not a visreward demonstration file "
                f"(format attribute {fmt!r}, expected {FORMAT_NAME!r})"
            )
        version = int(f.attrs.get("format_version", -1))
        if version != FORMAT_VERSION:
            raise DatasetError(
                f"{str(path)!r} has format version {version}; this visreward "
                f"reads version {FORMAT_VERSION}"
            )
        try:
            data = f["data"]
            n = int(data.attrs["num_episodes"])
            episodes = []
            for i in range(n):
                g = data[f"demo_{i}"]
                arrays = {name: np.asarray(g[name][()]) for name in _ARRAYS}
                episodes.append(
                    Episode(
                        **arrays,
                        seed=int(g.attrs["seed"]),
                        kind=str(g.attrs["kind"]),
                        episode_success=bool(g.attrs["success"]),
                        episode_length=int(g.attrs["length"]),
                    )
                )
            return DemoDataset(
                episodes=tuple(episodes),
                task=json.loads(f.attrs["task"]),
                seed=int(f.attrs["seed"]),
                created_by=json.loads(f.attrs["created_by"]),
                config=json.loads(f.attrs["config"]),
            )
        except (KeyError, OSError, ValueError) as exc:
            raise DatasetError(f"{str(path)!r} is damaged or incomplete: {exc}") from None
