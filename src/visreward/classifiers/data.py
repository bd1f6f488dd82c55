"""Training data for the classifiers: the by-episode validation split, class balance,
augmentation, minibatches, and a synthetic toy task for tests and benchmarks.

Frames of one episode are strongly correlated, so the validation set that picks the best
epoch is held out by whole episodes, never by frame.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from visreward.demos.dataset import DemoDataset, Episode, FrameSet
from visreward.errors import ConfigError
from visreward.tasks.camera import IMAGE_SIZE


def split_by_episode(episode: np.ndarray, success: np.ndarray, val_fraction: float,
                     seed: int, *, tries: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks ``(train, val)`` over frames, holding out whole episodes.

    Args:
        episode: (N,) int64 episode index of each frame.
        success: (N,) bool labels; among up to ``tries`` seeded draws the first whose
            validation frames hold both classes is taken (when one exists).
        val_fraction: share of episodes held out, rounded, at least one when > 0 and there
            are two or more episodes; 0 gives an empty validation mask.
        seed: seeds the draw.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise ConfigError(f"val_fraction must be in [0, 1), got {val_fraction}")
    ids = np.unique(episode)
    n_val = 0 if val_fraction == 0 else max(1, round(val_fraction * len(ids)))
    if n_val and len(ids) < 2:
        warnings.warn("one episode only: no validation split, the last epoch is kept",
                      RuntimeWarning, stacklevel=2)
        n_val = 0
    if n_val == 0:
        return np.ones(len(episode), dtype=bool), np.zeros(len(episode), dtype=bool)
    n_val = min(n_val, len(ids) - 1)
    rng = np.random.default_rng(seed)
    val_mask = np.zeros(len(episode), dtype=bool)
    for _ in range(tries):
        val_ids = rng.permutation(ids)[:n_val]
        val_mask = np.isin(episode, val_ids)
        labels = success[val_mask]
        if labels.any() and not labels.all():
            break
    return ~val_mask, val_mask


def class_balance_weight(success: np.ndarray) -> float:
    """``negatives / positives`` of (N,) bool labels (1.0 when a class is missing)."""
    pos = int(np.count_nonzero(success))
    neg = len(success) - pos
    return 1.0 if pos == 0 or neg == 0 else neg / pos


def augment_batch(frames: torch.Tensor, gen: torch.Generator, *, pad: int = 4,
                  brightness: float = 0.1) -> torch.Tensor:
    """Random shifts (replicate-pad ``pad`` px, random crop back) and per-frame brightness
    scaling in ``[1 - brightness, 1 + brightness]``: (B, H, W, 3) uint8 -> same."""
    b, h, w, _ = frames.shape
    x = frames.permute(0, 3, 1, 2).float()
    x = F.pad(x, (pad, pad, pad, pad), mode="replicate")
    offs = torch.randint(0, 2 * pad + 1, (b, 2), generator=gen)
    x = torch.stack([x[i, :, int(dy):int(dy) + h, int(dx):int(dx) + w]
                     for i, (dy, dx) in enumerate(offs)])
    scale = 1.0 + (torch.rand(b, 1, 1, 1, generator=gen) * 2 - 1) * brightness
    x = (x * scale).clamp_(0, 255).round_()
    return x.to(torch.uint8).permute(0, 2, 3, 1).contiguous()


class Batches:
    """Shuffled minibatches of a :class:`FrameSet` as torch tensors.

    Yields ``(frames (B, H, W, 3) uint8, success (B,) float32, progress (B,) float32)``; a
    last batch of one frame is dropped (BatchNorm needs two).
    """

    def __init__(self, fs: FrameSet, batch_size: int, *, shuffle: bool,
                 rng: np.random.Generator | None = None) -> None:
        self.frames = torch.from_numpy(np.ascontiguousarray(fs.frames))
        self.success = torch.from_numpy(fs.success.astype(np.float32))
        self.progress = torch.from_numpy(fs.progress.astype(np.float32))
        self.batch_size, self.shuffle, self.rng = batch_size, shuffle, rng

    def __len__(self) -> int:
        n = len(self.frames)
        return n // self.batch_size + (n % self.batch_size > 1)

    def __iter__(self) -> Iterator[tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
        n = len(self.frames)
        if self.shuffle:
            assert self.rng is not None
            order = torch.from_numpy(self.rng.permutation(n))
        else:
            order = torch.arange(n)
        for i in range(0, n, self.batch_size):
            idx = order[i:i + self.batch_size]
            if self.shuffle and len(idx) < 2:
                continue
            yield self.frames[idx], self.success[idx], self.progress[idx]


def synthetic_dataset(n_episodes: int = 10, length: int = 100, *, seed: int = 0,
                      task: str = "synthetic", camera: dict[str, Any] | None = None,
                      size: int = IMAGE_SIZE, square: int = 24) -> DemoDataset:
    """A toy task for tests, benchmarks and smoke runs (no simulator needed).

    Each episode has dark noisy frames (values 0..59); from a random onset in the middle
    third on, a bright (230) ``square`` x ``square`` patch at a random place marks success.
    ``progress`` is ``t / (length - 1)``.

    Returns:
        A :class:`DemoDataset` of ``n_episodes`` episodes of ``length`` frames
        ``(size, size, 3) uint8``, task dict ``{"name": task, "camera": camera}``.
    """
    if length < 3 or n_episodes < 1 or not 0 < square < size:
        raise ConfigError("synthetic_dataset needs length >= 3, n_episodes >= 1, "
                          "0 < square < size")
    rng = np.random.default_rng(seed)
    episodes = []
    for i in range(n_episodes):
        frames = rng.integers(0, 60, size=(length, size, size, 3), dtype=np.uint8)
        onset = int(rng.integers(length // 3, max(2 * length // 3, length // 3 + 1)))
        success = np.arange(length) >= onset
        for t in np.flatnonzero(success):
            y, x = rng.integers(0, size - square, size=2)
            frames[t, y:y + square, x:x + square] = 230
        measures = (~success).astype(np.float64)
        episodes.append(Episode(
            frames=frames, success=success,
            progress=(np.arange(length) / (length - 1)).astype(np.float32),
            measures=measures, states=np.zeros((length, 1)),
            actions=np.zeros((length, 1), np.float32), dense=-measures.astype(np.float32),
            sparse=success.astype(np.float32), seed=seed * 100_003 + i))
    return DemoDataset(episodes=tuple(episodes), task={"name": task, "camera": camera},
                       seed=seed)


PROGRESS_TARGETS = ("time", "completion")
"""What the progress head regresses (a training option, ``progress_target``)."""


def completion_progress(success: np.ndarray, episode: np.ndarray) -> np.ndarray:
    """Task completion per frame, from the success labels alone: in each episode (frames in
    order, grouped by ``episode``), ``min(t / k, 1)`` where ``k`` is the index of its first
    success frame (1 from there on), and 0 for every frame of an episode with no success.

    Unlike the paper's ``t / (length - 1)``, this rises only while the task is being done,
    so on an expert's approach it grows as the gap to the goal closes (used by
    ``visual-progress``; see the README).

    >>> p = completion_progress(np.array([0, 0, 0, 1, 1, 0, 0]), np.array([0, 0, 0, 0, 0, 1, 1]))
    >>> [round(float(v), 3) for v in p]
    [0.0, 0.333, 0.667, 1.0, 1.0, 0.0, 0.0]
    """
    success = np.asarray(success, dtype=bool)
    episode = np.asarray(episode)
    out = np.zeros(len(success), dtype=np.float32)
    for ep in np.unique(episode):
        idx = np.flatnonzero(episode == ep)
        hits = np.flatnonzero(success[idx])
        if hits.size == 0:
            continue
        k = int(hits[0])
        t = np.arange(len(idx), dtype=np.float64)
        out[idx] = np.minimum(t / k, 1.0) if k > 0 else 1.0
    return out


def progress_targets(fs: FrameSet, target: str) -> np.ndarray:
    """The progress head's regression target over ``fs`` for a ``progress_target`` option:
    the recorded ``t / (length - 1)`` (``"time"``) or :func:`completion_progress`."""
    if target == "completion":
        return completion_progress(fs.success, fs.episode)
    if target == "time":
        return fs.progress
    raise ConfigError(f"progress_target must be one of {', '.join(PROGRESS_TARGETS)}, "
                      f"got {target!r}")

