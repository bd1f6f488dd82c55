"""The classifier checkpoint: one ``torch.save`` file of plain data, read with ``weights_only``.

Layout (format ``FORMAT_NAME``, version ``FORMAT_VERSION``)::

    {
      "format": "visreward-classifier", "format_version": 1,
      "state_dict": {parameter name: tensor},
      "metadata": {
        "task": str, "camera": dict | None, "image_size": int,
        "arch": str, "arch_config": ArchConfig.to_dict(),
        "input_normalization": {"dtype": "uint8", "layout": "NHWC", "scale": 1/255},
        "threshold": 0.5, "package_version": str, "torch_version": str,
        "data_sha256": str (DemoDataset.fingerprint() of the training data),
        "train_config": dict, "metrics": dict, "created": ISO time,
      },
    }

Only str, int, float, bool, None, lists, dicts and tensors are stored, so the file loads with
``torch.load(weights_only=True)`` and unpickles no code. Files are written to a temporary file
beside the target and renamed into place, so a reader never sees half a checkpoint.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from visreward.errors import CheckpointError
from visreward.io import atomic_path

FORMAT_NAME = "visreward-classifier"
FORMAT_VERSION = 1
REQUIRED_METADATA = ("task", "camera", "image_size", "arch", "arch_config",
                     "input_normalization", "threshold", "package_version")


def plain(value: Any) -> Any:
    """``value`` as plain Python data (numpy scalars and arrays, tuples and paths converted),
    so that it survives ``torch.load(weights_only=True)``."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None or isinstance(value, bool):
        return value
    for kind in (str, int, float):  # exact builtins: subclasses (TorchVersion) won't unpickle
        if isinstance(value, kind):
            return kind(value)
    return str(value)


def save_checkpoint(path: str | os.PathLike[str], state_dict: Mapping[str, torch.Tensor],
                    metadata: Mapping[str, Any]) -> Path:
    """Write weights and metadata to ``path`` atomically; returns the path."""
    missing = [k for k in REQUIRED_METADATA if k not in metadata]
    if missing:
        raise CheckpointError(f"checkpoint metadata lacks {missing}")
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise CheckpointError(f"output folder {str(parent)!r} does not exist")
    payload = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "state_dict": {k: v.detach().cpu().clone() for k, v in state_dict.items()},
        "metadata": plain(metadata),
    }
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return path


def load_checkpoint(path: str | os.PathLike[str]) -> tuple[dict[str, torch.Tensor],
                                                           dict[str, Any]]:
    """Read and validate a checkpoint: ``(state_dict, metadata)``.

    Raises:
        CheckpointError: the file is missing, not a torch file, truncated, written by
            something else, of another format version, or lacks metadata.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"classifier checkpoint {str(path)!r} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # unpickling/zip/EOF errors all mean "not a checkpoint"
        detail = next((line.strip() for line in str(exc).splitlines()
                       if "Unsupported" in line), str(exc).splitlines()[0] if str(exc) else "")
        raise CheckpointError(
            f"{str(path)!r} is not a readable classifier checkpoint (corrupt, truncated or "
            f"foreign): {type(exc).__name__}: {detail[:300]}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT_NAME:
        fmt = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"{str(path)!r} is not a visreward classifier checkpoint "
                              f"(format {fmt!r}, expected {FORMAT_NAME!r})")
    version = payload.get("format_version")
    if version != FORMAT_VERSION:
        raise CheckpointError(f"{str(path)!r} has checkpoint format version {version!r}; this "
                              f"visreward reads version {FORMAT_VERSION}")
    state, meta = payload.get("state_dict"), payload.get("metadata")
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise CheckpointError(f"{str(path)!r} has no valid state_dict")
    if not isinstance(meta, dict):
        raise CheckpointError(f"{str(path)!r} has no metadata")
    missing = [k for k in REQUIRED_METADATA if k not in meta]
    if missing:
        raise CheckpointError(f"{str(path)!r} metadata lacks {missing}")
    return state, meta


def _same(a: Any, b: Any) -> bool:
    """Equality of JSON-like values, with floats compared to a relative 1e-6."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if (isinstance(a, int | float) and isinstance(b, int | float)
            and not isinstance(a, bool) and not isinstance(b, bool)):
        return math.isclose(float(a), float(b), rel_tol=1e-6, abs_tol=1e-9)
    return bool(a == b)


def check_metadata_compatible(meta: Mapping[str, Any], task_name: str,
                              camera: Mapping[str, Any] | None,
                              revision: int | None = None) -> None:
    """Raise :class:`CheckpointError` unless ``meta`` was trained for this task and camera
    (and, when ``revision`` is given, this revision of the task; checkpoints written before
    revisions existed count as revision 1)."""
    if meta["task"] != task_name:
        raise CheckpointError(f"this classifier was trained for task {meta['task']!r}, "
                              f"not {task_name!r}")
    have = int(meta.get("task_revision", 1))
    if revision is not None and have != revision:
        raise CheckpointError(f"this classifier was trained on revision {have} of task "
                              f"{task_name!r}, which is now at revision {revision}: its "
                              f"frames looked different; retrain it")
    want = None if camera is None else plain(camera)
    if not _same(meta["camera"], want):
        raise CheckpointError(f"camera mismatch for task {task_name!r}: the classifier was "
                              f"trained with {meta['camera']!r}, the caller uses {want!r}")
