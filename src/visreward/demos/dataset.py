"""The on-disk demonstration format (HDF5, laid out like robomimic's) and its validation.

Layout of a file (``FORMAT_NAME``, version 1 or 2, see below)::

    /                      attrs: format, format_version, task (JSON), created_by (JSON:
                           package versions, git commit), seed, config (JSON),
                           labelled (bool; absent in older files: True)
    /data                  attrs: total (frames), num_episodes
    /data/demo_0           attrs: seed (-1: none), kind ("expert" | "random" |
                                  "noisy-expert" | "wander" | "slow-expert" |
                                  "recorded"), success (episode-level),
                                  length (episode length), name (optional, e.g. a video's
                                  file name; absent: "demo_<i>")
        frames     (T, H, W, 3) uint8   RGB after each step (the state the step produced)
        success    (T,) bool            success label per frame: the oracle's (measure <
                                        threshold) unless relabelled; a person's in
                                        recorded episodes
        progress   (T,) float32         task progress t / (T - 1), the T-CNN's target
        measures   (T,) float64         oracle measure after each step      [oracle]
        states     (T, S) float64       flat observation after each step    [oracle]
        actions    (T, A) float32       action of each step                 [oracle]
        dense      (T,) float32         oracle dense reward                 [oracle]
        sparse     (T,) float32         oracle sparse reward                [oracle]
        reset_state (S,) float64        flat observation of the reset, before the first
                                        step (optional: absent in files written before
                                        it was recorded; see :attr:`Episode.reset_state`)

Versions: a simulator episode (kinds in SIMULATOR_KINDS) holds
every array. A ``recorded`` episode (``visreward demos import``: a real robot's videos or
frames) has no simulator, so its ``[oracle]`` arrays are absent (``None`` on
:class:`Episode`); such a dataset's ``task`` says ``"source": "recorded"`` and ``"camera":
null``. Version 2 allows absent arrays and the ``recorded`` kind; a file that needs neither
is written as version 1 (which it also is), so older visreward installs keep reading
simulator datasets. Both versions are read.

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
FORMAT_VERSION = 2
"""The newest version; :data:`READ_VERSIONS` are read."""
READ_VERSIONS = (1, 2)
SIMULATOR_KINDS = ("expert", "random", "noisy-expert", "wander", "slow-expert")
RECORDED = "recorded"
"""The kind of an episode recorded outside a simulator (and a dataset ``task``'s source)."""
EPISODE_KINDS = (*SIMULATOR_KINDS, RECORDED)
_LABELS = ("frames", "success", "progress")
ORACLE_ARRAYS = ("measures", "states", "actions", "dense", "sparse")
"""Arrays that need the simulator: required in simulator episodes, optional in recorded ones."""
_ARRAYS = (*_LABELS, *ORACLE_ARRAYS)
OPTIONAL_ARRAYS = ("reset_state",)
"""Arrays an episode may lack in any version (older files were written without them)."""


@dataclass(frozen=True)
class Episode:
    """One recorded episode of T steps (arrays as in the module docstring).

    The ``[oracle]`` arrays (:data:`ORACLE_ARRAYS`) are required for simulator kinds and
    may be ``None`` for ``kind="recorded"``; ``seed`` is -1 where there is none; ``name``
    ("" : ``demo_<i>`` in its dataset) identifies the episode in a labels file.
    """

    frames: np.ndarray
    success: np.ndarray
    progress: np.ndarray
    measures: np.ndarray | None = None
    states: np.ndarray | None = None
    actions: np.ndarray | None = None
    dense: np.ndarray | None = None
    sparse: np.ndarray | None = None
    seed: int = -1
    kind: str = "expert"
    episode_success: bool = False
    episode_length: int = 0
    name: str = ""
    reset_state: np.ndarray | None = None
    """The flat observation the episode started from (before its first step): with it the
    first step is a whole transition (observation, action, next observation). ``None`` in
    files recorded before it was stored, and in recorded episodes without states."""

    def __post_init__(self) -> None:
        t = len(self.frames)
        if self.frames.ndim != 4 or self.frames.shape[-1] != 3 or self.frames.dtype != np.uint8:
            raise DatasetError(
                f"episode frames must be (T, H, W, 3) uint8, got {self.frames.shape} "
                f"{self.frames.dtype}"
            )
        if self.kind not in EPISODE_KINDS:
            raise DatasetError(f"episode kind {self.kind!r} is not one of {EPISODE_KINDS}")
        for name in _ARRAYS[1:]:
            arr = getattr(self, name)
            if arr is None:
                if name in _LABELS or self.kind != RECORDED:
                    raise DatasetError(
                        f"a {self.kind!r} episode needs {name!r} (only recorded episodes "
                        f"may lack the simulator's arrays {ORACLE_ARRAYS})"
                    )
            elif len(arr) != t:
                raise DatasetError(f"episode {name} has {len(arr)} rows, frames have {t}")
        r = self.reset_state
        if r is not None and (self.states is None or r.shape != self.states.shape[1:]):
            raise DatasetError(
                f"episode reset_state has shape {r.shape}, its states' rows "
                f"{None if self.states is None else self.states.shape[1:]}"
            )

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
    labelled: bool = True
    """False for recordings imported without labels: every frame reads failure, and
    :meth:`frame_set` (classifier training and scoring) refuses them until relabelled."""

    def __post_init__(self) -> None:
        if not self.episodes:
            raise DatasetError("a dataset needs at least one episode")
        shapes = {e.frames.shape[1:] for e in self.episodes}
        if len(shapes) != 1:
            raise DatasetError(f"all episodes must share one frame shape, got {sorted(shapes)}")
        kinds = {e.kind == RECORDED for e in self.episodes}
        if kinds != {self.recorded}:
            raise DatasetError(
                "a recorded dataset (task source 'recorded') holds recorded episodes only, "
                "and a simulator dataset none"
            )
        names = self.episode_names
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise DatasetError(f"episode names must be unique, {dup} repeat")

    @property
    def image_shape(self) -> tuple[int, ...]:
        return tuple(self.episodes[0].frames.shape[1:])

    @property
    def task_name(self) -> str:
        return str(self.task["name"])

    @property
    def camera(self) -> dict[str, Any] | None:
        return self.task.get("camera")

    @property
    def recorded(self) -> bool:
        """Recorded outside a simulator (``visreward demos import``): no oracle, no camera;
        its task is named by the user, not taken from the task registry."""
        return self.task.get("source") == RECORDED

    @property
    def episode_names(self) -> list[str]:
        """Each episode's ``name``, or ``demo_<i>`` for one without."""
        return [e.name or f"demo_{i}" for i, e in enumerate(self.episodes)]

    def frame_set(self, kinds: Sequence[str] | None = None) -> FrameSet:
        """Stack the episodes (of the given kinds, default all) for classifier training."""
        if not self.labelled:
            raise DatasetError(
                "this dataset has no success labels yet (imported without --labels): "
                "label it (visreward demos label), then give it the labels "
                "(visreward demos relabel)"
            )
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
    # (only recorded episodes may lack oracle arrays; only imports are unlabelled)
    needs_v2 = ds.recorded or not ds.labelled
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT_NAME
        f.attrs["format_version"] = FORMAT_VERSION if needs_v2 else 1
        f.attrs["labelled"] = bool(ds.labelled)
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
            if e.name:
                g.attrs["name"] = e.name
            for name in (*_ARRAYS, *OPTIONAL_ARRAYS):
                arr = getattr(e, name)
                if arr is None:
                    continue
                comp = (
                    {"compression": "gzip", "compression_opts": 4} if name == "frames" else {}
                )
                g.create_dataset(name, data=arr, **comp)
    return path


def _read_episode(g: Any, version: int) -> Episode:
    """One episode's HDF5 group. Version 1 files hold every array: a missing one reads as
    damage there (a ``KeyError``)."""
    arrays = {name: np.asarray(g[name][()]) for name in _ARRAYS
              if version == 1 or name in _LABELS or name in g}
    arrays.update({name: np.asarray(g[name][()]) for name in OPTIONAL_ARRAYS if name in g})
    return Episode(**arrays, seed=int(g.attrs["seed"]), kind=str(g.attrs["kind"]),
                   episode_success=bool(g.attrs["success"]),
                   episode_length=int(g.attrs["length"]), name=str(g.attrs.get("name", "")))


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
        if version not in READ_VERSIONS:
            raise DatasetError(
                f"{str(path)!r} has format version {version}; this visreward "
                f"reads versions {', '.join(map(str, READ_VERSIONS))}"
            )
        try:
            data = f["data"]
            n = int(data.attrs["num_episodes"])
            episodes = tuple(_read_episode(data[f"demo_{i}"], version) for i in range(n))
            return DemoDataset(
                episodes=episodes,
                task=json.loads(f.attrs["task"]),
                seed=int(f.attrs["seed"]),
                created_by=json.loads(f.attrs["created_by"]),
                config=json.loads(f.attrs["config"]),
                labelled=bool(f.attrs.get("labelled", True)),
            )
        except (KeyError, OSError, ValueError) as exc:
            raise DatasetError(f"{str(path)!r} is damaged or incomplete: {exc}") from None
        except DatasetError as exc:
            raise DatasetError(f"{str(path)!r}: {exc}") from None
