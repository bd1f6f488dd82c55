"""``SuccessClassifier``: a trained model plus its metadata, with a numpy inference API.

Training code uses the module's ``forward`` (logits); everything else calls
:meth:`SuccessClassifier.predict`, which checks its input, runs in eval mode under
``torch.inference_mode`` (or in onnxruntime) and returns numpy probabilities.

>>> clf = SuccessClassifier.load("reacher-tcnn.pt")           # doctest: +SKIP
>>> clf.check_compatible("reacher", task.camera.to_dict())    # doctest: +SKIP
>>> p = clf.predict(frames)  # frames (N, 160, 160, 3) uint8 -> (N,) float32   # doctest: +SKIP
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from visreward import __version__
from visreward.classifiers.checkpoint import (
    check_metadata_compatible,
    load_checkpoint,
    save_checkpoint,
)
from visreward.classifiers.engines import ENGINES, OnnxEngine, TorchEngine, make_engine
from visreward.classifiers.models import INPUT_NORMALIZATION, ArchConfig, build_model
from visreward.errors import CheckpointError, ConfigError

DEFAULT_THRESHOLD = 0.5
MAX_CHUNK = 256
"""Frames per engine call; larger inputs are split to bound memory."""


class SuccessClassifier:
    """A success classifier for one task and camera.

    Attributes:
        model: the trained ``nn.Module`` (training ``forward``: uint8 NHWC -> logits).
        metadata: task, camera, architecture, threshold, data hash, config, metrics (see
            :mod:`visreward.classifiers.checkpoint`).
        engine_name: ``"torch"``, ``"onnx"`` or ``"auto"`` (onnxruntime, else PyTorch).
        num_threads: inference threads (``None``: PyTorch's current count).
    """

    def __init__(self, model: nn.Module, metadata: Mapping[str, Any], *,
                 engine: str = "auto", num_threads: int | None = None) -> None:
        if engine not in ENGINES:
            raise ConfigError(f"engine must be one of {ENGINES}, got {engine!r}")
        self.model = model.eval()
        self.metadata: dict[str, Any] = dict(metadata)
        self.engine_name = engine
        self.num_threads = num_threads
        self._engine: TorchEngine | OnnxEngine | None = None

    def __getstate__(self) -> dict[str, Any]:
        """Picklable (subprocess envs, Ray, deep copies): the engine is rebuilt on use."""
        state = dict(self.__dict__)
        state["_engine"] = None
        return state

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_model(cls, model: nn.Module, *, arch: str, task: Mapping[str, Any],
                   data_sha256: str = "", train_config: Mapping[str, Any] | None = None,
                   metrics: Mapping[str, Any] | None = None,
                   threshold: float = DEFAULT_THRESHOLD, **kwargs: Any) -> SuccessClassifier:
        """Wrap a trained model; ``task`` is a ``DemoDataset.task`` dict (name, camera)."""
        cfg: ArchConfig = model.cfg  # type: ignore[assignment]
        meta = {
            "task": str(task["name"]),
            "camera": task.get("camera"),
            "task_revision": int(task.get("revision", 1)),
            "image_size": cfg.image_size,
            "arch": arch,
            "arch_config": cfg.to_dict(),
            "input_normalization": dict(INPUT_NORMALIZATION),
            "threshold": float(threshold),
            "package_version": __version__,
            "torch_version": torch.__version__,
            "data_sha256": data_sha256,
            "train_config": dict(train_config or {}),
            "metrics": dict(metrics or {}),
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        }
        return cls(model, meta, **kwargs)

    @classmethod
    def load(cls, path: str | os.PathLike[str], *, engine: str = "auto",
             num_threads: int | None = None) -> SuccessClassifier:
        """Read a checkpoint written by :meth:`save` (``CheckpointError`` if it is not one)."""
        state, meta = load_checkpoint(path)
        try:
            cfg = ArchConfig.from_dict(meta["arch_config"])
            model = build_model(cfg)
            model.load_state_dict(state, strict=True)
        except (ConfigError, RuntimeError, TypeError) as exc:
            raise CheckpointError(f"{str(path)!r}: weights do not fit the stored architecture: "
                                  f"{str(exc)[:300]}") from None
        return cls(model, meta, engine=engine, num_threads=num_threads)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write weights and metadata to one file, atomically."""
        return save_checkpoint(path, self.model.state_dict(), self.metadata)

    # ------------------------------------------------------------------ properties
    @property
    def task_name(self) -> str:
        return str(self.metadata["task"])

    @property
    def camera(self) -> dict[str, Any] | None:
        return self.metadata["camera"]

    @property
    def arch(self) -> str:
        return str(self.metadata["arch"])

    @property
    def image_size(self) -> int:
        return int(self.metadata["image_size"])

    @property
    def threshold(self) -> float:
        return float(self.metadata["threshold"])

    @property
    def has_progress(self) -> bool:
        return ArchConfig.from_dict(self.metadata["arch_config"]).has_progress

    @property
    def progress_target(self) -> str:
        """What the progress head was trained to regress (``"time"`` for checkpoints that
        predate the option): the target its scoring and refinement use."""
        return str(self.metadata.get("train_config", {}).get("progress_target", "time"))

    @property
    def engine(self) -> TorchEngine | OnnxEngine:
        """The inference engine, built on first use (ONNX export happens here)."""
        if self._engine is None:
            self._engine = make_engine(self.model, self.engine_name, self.num_threads,
                                       image_size=self.image_size)
        return self._engine

    def warm_up(self) -> SuccessClassifier:
        """Build the engine now and run one blank frame through it, so that the ONNX export
        (about 1 s) and the first call's allocations happen at set-up, not inside a timed
        training or test loop. Returns ``self``."""
        s = self.image_size
        self._run(np.zeros((1, s, s, 3), dtype=np.uint8))
        return self

    def set_engine(self, engine: str, num_threads: int | None = None) -> None:
        """Switch engine or thread count; the engine is rebuilt on the next call."""
        if engine not in ENGINES:
            raise ConfigError(f"engine must be one of {ENGINES}, got {engine!r}")
        self.engine_name, self.num_threads, self._engine = engine, num_threads, None

    def check_compatible(self, task_name: str, camera: Mapping[str, Any] | None,
                         revision: int | None = None) -> None:
        """Raise :class:`CheckpointError` unless trained for this task and camera dict (and,
        when given, this revision of the task's definition)."""
        check_metadata_compatible(self.metadata, task_name, camera, revision)

    # ------------------------------------------------------------------ inference
    def _check_frames(self, frames: Any) -> np.ndarray:
        s = self.image_size
        expected = f"expected frames of shape (N, {s}, {s}, 3) and dtype uint8"
        if not isinstance(frames, np.ndarray):
            raise ValueError(f"{expected}, got a {type(frames).__name__}")
        if frames.dtype != np.uint8:
            raise ValueError(f"{expected}, got dtype {frames.dtype}")
        if frames.ndim != 4 or frames.shape[1:] != (s, s, 3):
            raise ValueError(f"{expected}, got shape {frames.shape}")
        if not frames.flags.writeable:  # torch.from_numpy warns on read-only arrays
            return frames.copy()
        return np.ascontiguousarray(frames)

    def _run(self, frames: Any) -> tuple[np.ndarray, np.ndarray | None]:
        x = self._check_frames(frames)
        if len(x) == 0:
            empty = np.zeros(0, dtype=np.float32)
            return empty, (empty if self.has_progress else None)
        parts = [self.engine(x[i:i + MAX_CHUNK]) for i in range(0, len(x), MAX_CHUNK)]
        prob = np.concatenate([p for p, _ in parts])
        progs = [q for _, q in parts]
        prog = None if progs[0] is None else np.concatenate([q for q in progs if q is not None])
        return prob, prog

    def predict(self, frames: np.ndarray) -> np.ndarray:
        """Success probabilities: frames (N, S, S, 3) uint8 -> (N,) float32 in [0, 1]."""
        return self._run(frames)[0]

    def classify(self, frames: np.ndarray) -> np.ndarray:
        """Success decisions at the stored threshold: (N, S, S, 3) uint8 -> (N,) bool."""
        return self.predict(frames) >= self.threshold

    def predict_heads(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Both heads from one forward: frames (N, S, S, 3) uint8 -> (success probabilities
        (N,) float32 in [0, 1], progress (N,) float32 or ``None`` without a progress head)."""
        return self._run(frames)

    def predict_progress(self, frames: np.ndarray) -> np.ndarray:
        """Estimated task completion t / (j - 1): (N, S, S, 3) uint8 -> (N,) float32."""
        if not self.has_progress:
            raise ConfigError(f"architecture {self.arch!r} has no progress head")
        prog = self._run(frames)[1]
        assert prog is not None
        return prog

    def __repr__(self) -> str:
        return (f"SuccessClassifier(task={self.task_name!r}, arch={self.arch!r}, "
                f"engine={self.engine_name!r})")
