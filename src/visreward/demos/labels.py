"""The labels file: a person's success labels for the episodes of a recording or dataset.

Read by ``visreward demos import --labels`` and ``visreward demos relabel``; written by the
labelling page of ``visreward demos label``. Schema (JSON, exactly these keys)::

    {
      "format": "visreward-labels",
      "version": 1,
      "episodes": {
        "<episode name>": {"first_success": 7},       # frames 7.. succeed, 0..6 fail
        "<episode name>": {"first_success": null},    # the episode never succeeds
        "<episode name>": {"labels": [0, 0, 1, 1, 0]} # one 0/1 (or false/true) per frame
      }
    }

An episode's name is its video's file name without the suffix (``grasp_03.mp4`` ->
``grasp_03``), its frame folder's name, or (datasets made by ``demos collect``)
``demo_<i>``. Frame indices count from 0. Every episode needs an entry, and every entry an
episode.

>>> lab = EpisodeLabels(first_success=2)
>>> lab.success(4, "x").tolist()
[False, False, True, True]
>>> from_success([False, True, True])
EpisodeLabels(first_success=1, frames=None)
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from visreward.demos.dataset import DemoDataset
from visreward.errors import ConfigError
from visreward.io import file_sha256

LABELS_FORMAT = "visreward-labels"
LABELS_VERSION = 1
_SCHEMA_HINT = (
    '{"format": "visreward-labels", "version": 1, "episodes": {NAME: {"first_success": '
    'INDEX or null} or {"labels": [0, 1, ...]}}}'
)


@dataclass(frozen=True)
class EpisodeLabels:
    """One episode's labels: ``first_success`` (frame index, ``None``: never) or, when
    ``frames`` is given, one bool per frame."""

    first_success: int | None = None
    frames: tuple[bool, ...] | None = None

    def success(self, n_frames: int, where: str) -> np.ndarray:
        """(n_frames,) bool labels; :class:`ConfigError` naming ``where`` if they do not fit."""
        if self.frames is not None:
            if len(self.frames) != n_frames:
                raise ConfigError(
                    f"{where}: {len(self.frames)} per-frame labels for {n_frames} frames"
                )
            return np.asarray(self.frames, dtype=bool)
        k = self.first_success
        if k is not None and k >= n_frames:
            raise ConfigError(
                f"{where}: first_success {k} is past the last frame ({n_frames - 1}; the "
                f"episode has {n_frames} frames, counted from 0)"
            )
        return np.arange(n_frames) >= (n_frames if k is None else k)

    def to_json(self) -> dict[str, Any]:
        if self.frames is not None:
            return {"labels": [int(v) for v in self.frames]}
        return {"first_success": self.first_success}


def from_success(success: Sequence[bool] | np.ndarray) -> EpisodeLabels:
    """The shortest entry for (T,) labels: ``first_success`` when they are failures then
    successes, else per-frame labels."""
    s = np.asarray(success, dtype=bool)
    k = int(np.argmax(s)) if s.any() else len(s)
    if s[k:].all():
        return EpisodeLabels(first_success=None if k == len(s) else k)
    return EpisodeLabels(frames=tuple(bool(v) for v in s))


def _entry(name: str, value: Any, where: str) -> EpisodeLabels:
    bad = f"{where}: episode {name!r} needs {{'first_success': INDEX or null}} or " \
          f"{{'labels': [0, 1, ...]}}, got {value!r}"
    if not isinstance(value, dict) or len(value) != 1:
        raise ConfigError(bad)
    ((key, v),) = value.items()
    if key == "first_success":
        if v is None:
            return EpisodeLabels(None)
        if isinstance(v, int) and not isinstance(v, bool) and v >= 0:
            return EpisodeLabels(v)
        raise ConfigError(f"{where}: episode {name!r}: first_success must be a frame index "
                          f">= 0 or null, got {v!r}")
    if key == "labels":
        if not isinstance(v, list) or not v:
            raise ConfigError(f"{where}: episode {name!r}: labels must be a non-empty list")
        for i, x in enumerate(v):
            if x not in (0, 1) or isinstance(x, float):  # 0, 1, false, true
                raise ConfigError(f"{where}: episode {name!r}: label of frame {i} must be "
                                  f"0 or 1 (or false/true), got {x!r}")
        return EpisodeLabels(frames=tuple(bool(x) for x in v))
    raise ConfigError(bad)


def read_labels(path: str | os.PathLike[str]) -> dict[str, EpisodeLabels]:
    """Read and validate a labels file: episode name -> :class:`EpisodeLabels`.

    Raises:
        ConfigError: naming the file (and episode, frame) that breaks the schema.
    """
    where = str(path)
    try:
        doc = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError(f"labels file {where!r} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"labels file {where!r} is not readable JSON: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != LABELS_FORMAT:
        fmt = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise ConfigError(f"{where!r} is not a visreward labels file (format {fmt!r}); "
                          f"expected {_SCHEMA_HINT}")
    if doc.get("version") != LABELS_VERSION:
        raise ConfigError(f"{where!r} is labels version {doc.get('version')!r}; this "
                          f"visreward reads version {LABELS_VERSION}")
    extra = sorted(set(doc) - {"format", "version", "episodes"})
    if extra:
        raise ConfigError(f"{where!r} has unknown keys {extra}; expected {_SCHEMA_HINT}")
    episodes = doc.get("episodes")
    if not isinstance(episodes, dict) or not episodes:
        raise ConfigError(f"{where!r}: 'episodes' must be a non-empty object; expected "
                          f"{_SCHEMA_HINT}")
    return {str(name): _entry(str(name), value, where) for name, value in episodes.items()}


def check_names(labels: Mapping[str, Any], episodes: Mapping[str, str], labels_path: str,
                source: str) -> None:
    """Raise :class:`ConfigError` unless ``labels`` has exactly the episodes of ``source``.

    Args:
        episodes: episode name -> where it comes from (a file, or ``source``).
    """
    unknown = [n for n in labels if n not in episodes]
    missing = [n for n in episodes if n not in labels]
    problems = []
    if unknown:
        hints = []
        for n in unknown:
            close = difflib.get_close_matches(n, list(episodes), n=1)
            hints.append(f"{n!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        problems.append(f"labels for episode(s) {', '.join(hints)} that {source!r} does not "
                        f"hold (it holds {', '.join(map(repr, episodes))})")
    if missing:
        problems.append("no labels for episode(s) "
                        + ", ".join(f"{n!r} ({episodes[n]})" for n in missing))
    if problems:
        raise ConfigError(f"{labels_path!r}: " + "; ".join(problems))


def episode_summary(success: np.ndarray) -> tuple[bool, int]:
    """``(episode_success, episode_length)`` of (T,) labels: success when the last frame is
    labelled success; the length is the 1-based first success frame (T if none), as the
    oracle's :func:`~visreward.tasks.episode_length`."""
    s = np.asarray(success, dtype=bool)
    return bool(s[-1]), int(np.argmax(s)) + 1 if s.any() else len(s)


def relabel(ds: DemoDataset, labels: Mapping[str, EpisodeLabels],
            labels_path: str | os.PathLike[str], source: str = "dataset") -> DemoDataset:
    """``ds`` with every episode's success labels (and episode success and length) taken
    from ``labels``; frames, progress t / (T - 1) and oracle arrays are kept. The config
    records the labels file (name and SHA-256) and that the labels are a person's."""
    names = ds.episode_names
    check_names(labels, {n: f"episode {i} of {source}" for i, n in enumerate(names)},
                str(labels_path), source)
    episodes = []
    for name, e in zip(names, ds.episodes, strict=True):
        success = labels[name].success(len(e), f"{labels_path}: episode {name!r}")
        ok, length = episode_summary(success)
        episodes.append(dataclasses.replace(e, success=success, episode_success=ok,
                                            episode_length=length))
    config = {**ds.config, "labels": {"file": Path(labels_path).name,
                                      "sha256": file_sha256(labels_path), "by": "person"}}
    return dataclasses.replace(ds, episodes=tuple(episodes), config=config, labelled=True)


def relabel_target(path: str | os.PathLike[str]) -> Path:
    """Where ``demos relabel`` writes by default: ``NAME-relabelled.h5`` beside ``NAME.h5``."""
    p = Path(path)
    return p.with_name(f"{p.stem}-relabelled{p.suffix or '.h5'}")
