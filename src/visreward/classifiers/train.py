"""Training a success classifier on a task's demonstrations.

>>> clf, history = train_classifier(load_dataset("reacher-train.h5"), "tcnn")  # doctest: +SKIP
>>> clf.save("reacher-tcnn.pt")                                                # doctest: +SKIP

Loss: ``BCE(success logit) + progress_weight * MSE(progress)`` (the second term only for
models with a progress head). A held-out set of whole episodes picks the best epoch (lowest
validation BCE) and stops training after ``patience`` epochs without improvement. Runs are
seeded and deterministic on CPU for a fixed thread count. With the defaults the 35 M
multiply-add ``cnn``/``tcnn`` train on 10 demos x 100 frames in about 1 to 2 minutes on
2 cores; ``max_minutes`` optionally caps a run (off by default: a cap depends on load).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn
from tqdm.auto import tqdm

from visreward.classifiers.api import SuccessClassifier
from visreward.classifiers.data import (
    PROGRESS_TARGETS,
    Batches,
    augment_batch,
    class_balance_weight,
    progress_targets,
    split_by_episode,
)
from visreward.classifiers.engines import torch_threads
from visreward.classifiers.metrics import classification_metrics, evaluate_classifier
from visreward.classifiers.models import ArchConfig, build_model, resolve_arch
from visreward.demos.dataset import DemoDataset, FrameSet
from visreward.devices import torch_device
from visreward.errors import ConfigError, DatasetError
from visreward.io import write_json_atomic


@dataclass(frozen=True)
class TrainConfig:
    """Hyperparameters of :func:`train_classifier`.

    Attributes:
        seed: seeds the split, initialisation, shuffling and augmentation.
        epochs: most passes over the training frames.
        batch_size: frames per step.
        lr: Adam learning rate.
        weight_decay: Adam L2 penalty.
        val_fraction: share of episodes held out to pick the best epoch (0: keep the last).
        progress_weight: weight of the progress MSE in the loss (models with that head).
        pos_weight: BCE weight of positive frames: ``None`` (1, keeps probabilities
            calibrated, the default), ``"balanced"`` (negatives / positives) or a number.
        patience: epochs without a better validation BCE before stopping (0: never stop).
        min_delta: how much lower the validation BCE must be to count as better.
        augment: random shifts of up to ``augment_shift`` px and +-10 % brightness on
            training frames.
        augment_shift: the largest shift of ``augment`` in pixels.
        precise_bn: after each epoch, recompute BatchNorm statistics over the training
            frames (one extra forward pass) so eval-mode predictions match training.
        precise_bn_frames: recompute them over this many training frames, drawn once from
            ``seed`` (``None``, the default: all of them). Population statistics need far
            fewer frames than a study's 10 000: on Fetch's 9600 training frames the pass
            over all of them took a third of the stride-4 T-CNN's epoch.
        max_minutes: optional wall-clock cap (``None``, the default: none); training stops
            after the step that passes it. A cap makes the result depend on the machine's
            load, so it is off unless asked for; ``epochs`` and ``patience`` bound the time.
        num_threads: PyTorch threads while training (``None``: keep the current count).
        kinds: episode kinds to train on (``None``: all).
        progress_target: what the progress head regresses: ``"time"``, the paper's
            ``t / (length - 1)``, or ``"completion"``, ``min(t / k, 1)`` with ``k`` the
            episode's first success frame and 0 in episodes without one
            (:func:`~visreward.classifiers.data.completion_progress`), which grows with the
            approach to the goal rather than with the clock.
        ignore_band: leave out of training the failure frames whose oracle measure is below
            ``ignore_band`` times the task's success threshold (e.g. 3: Fetch's frames 1 to
            3 cm from the goal, which look like its successes within a pixel or two); 0,
            the default, keeps every frame (Table 2 stays comparable). Needs simulator
            demonstrations (recorded ones have no measure).
        progress_bar: show a tqdm bar with loss and validation metrics.
    """

    seed: int = 0
    epochs: int = 30
    batch_size: int = 32
    lr: float = 1e-3
    weight_decay: float = 1e-4
    val_fraction: float = 0.2
    progress_weight: float = 1.0
    pos_weight: float | str | None = None
    patience: int = 6
    min_delta: float = 1e-3
    augment: bool = False
    augment_shift: int = 4
    precise_bn: bool = True
    precise_bn_frames: int | None = None
    max_minutes: float | None = None
    num_threads: int | None = None
    kinds: tuple[str, ...] | None = None
    ignore_band: float = 0.0
    progress_target: str = "time"
    progress_bar: bool = True

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 2:
            raise ConfigError(f"need epochs >= 1 and batch_size >= 2, got {self}")
        if not (self.lr > 0 and (self.max_minutes is None or self.max_minutes > 0)
                and self.progress_weight >= 0):
            raise ConfigError("lr and max_minutes must be > 0, progress_weight >= 0")
        if self.progress_target not in PROGRESS_TARGETS:
            raise ConfigError(f"progress_target must be one of {', '.join(PROGRESS_TARGETS)}, "
                              f"got {self.progress_target!r}")
        if isinstance(self.pos_weight, str) and self.pos_weight != "balanced":
            raise ConfigError(f"pos_weight must be None, 'balanced' or a number, "
                              f"got {self.pos_weight!r}")
        if isinstance(self.pos_weight, int | float) and self.pos_weight <= 0:
            raise ConfigError(f"pos_weight must be > 0, got {self.pos_weight}")
        if not isinstance(self.augment_shift, int) or not 0 <= self.augment_shift < 80:
            raise ConfigError(f"augment_shift must be an integer in [0, 80), got "
                              f"{self.augment_shift!r}")
        if not isinstance(self.ignore_band, int | float) or not (
                self.ignore_band == 0 or self.ignore_band > 1):
            raise ConfigError(f"ignore_band must be 0 (off) or a factor > 1 of the success "
                              f"threshold, got {self.ignore_band!r}")
        if self.precise_bn_frames is not None and (
                not isinstance(self.precise_bn_frames, int) or self.precise_bn_frames < 2):
            raise ConfigError(f"precise_bn_frames must be an integer >= 2 or None, got "
                              f"{self.precise_bn_frames!r}")
        if self.patience < 0 or self.min_delta < 0:
            raise ConfigError(f"patience and min_delta must be >= 0, got {self.patience}, "
                              f"{self.min_delta}")


@dataclass
class TrainHistory:
    """Per-epoch records (``epoch``, ``train_loss``, ``train_bce``, ``train_mse``,
    ``val_bce``, ``val_accuracy``, ``val_f1``, ``val_roc_auc``, ``seconds``), the best epoch
    (1-based), why training stopped, and the total time."""

    records: list[dict[str, float]] = field(default_factory=list)
    best_epoch: int = 0
    stop_reason: str = ""
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@contextmanager
def _seeded(seed: int, num_threads: int | None) -> Iterator[None]:
    """Seed torch, switch on deterministic algorithms, fix threads; restore all afterwards."""
    was_det = torch.are_deterministic_algorithms_enabled()
    with torch.random.fork_rng(devices=[]), torch_threads(num_threads):
        torch.manual_seed(seed)
        torch.use_deterministic_algorithms(True, warn_only=True)
        try:
            yield
        finally:
            torch.use_deterministic_algorithms(was_det)


def _on(model: nn.Module, *tensors: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """``tensors`` moved to ``model``'s device (a no-op on the CPU)."""
    dev = next(model.parameters()).device
    return tuple(t.to(dev, non_blocking=True) for t in tensors)


def _loss(model: nn.Module, frames: torch.Tensor, success: torch.Tensor,
          progress: torch.Tensor, cfg: TrainConfig,
          pos_weight: torch.Tensor | None) -> tuple[torch.Tensor, float, float]:
    """Total loss and its (BCE, MSE) parts for one batch."""
    logit, prog = model(frames)
    bce = F.binary_cross_entropy_with_logits(logit, success, pos_weight=pos_weight)
    if prog is None:
        return bce, bce.item(), math.nan
    mse = F.mse_loss(prog, progress)
    return bce + cfg.progress_weight * mse, bce.item(), mse.item()


def _recompute_bn_stats(model: nn.Module, fs: FrameSet, batch_size: int) -> None:
    """Set BatchNorm running statistics to the population statistics of ``fs`` under the
    current weights ("precise BN"). The running averages of a short, fast-moving training run
    lag the weights, and eval-mode predictions then differ from training-mode ones."""
    bns = [m for m in model.modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)]
    if not bns:
        return
    momenta = [bn.momentum for bn in bns]
    for bn in bns:
        bn.reset_running_stats()
        bn.momentum = None  # cumulative average over the pass
    model.train()
    with torch.no_grad():
        for frames, _, _ in Batches(fs, batch_size, shuffle=False):
            if len(frames) > 1:
                model(*_on(model, frames))
    for bn, momentum in zip(bns, momenta, strict=True):
        bn.momentum = momentum


def _bn_frames(tr: FrameSet, frames: int | None, seed: int) -> FrameSet:
    """The training frames that precise BN reads: ``frames`` of them drawn with ``seed``
    (in their order), or all."""
    if frames is None or frames >= len(tr):
        return tr
    keep = np.zeros(len(tr), dtype=bool)
    keep[np.random.default_rng(seed).choice(len(tr), frames, replace=False)] = True
    return tr.subset(keep)


def _validate(model: nn.Module, fs: FrameSet, batch_size: int) -> dict[str, float]:
    """Validation BCE (unweighted) and metrics of ``model`` on ``fs``."""
    model.eval()
    logits = []
    with torch.inference_mode():
        for frames, _, _ in Batches(fs, 4 * batch_size, shuffle=False):
            logits.append(model(*_on(model, frames))[0].cpu())
    logit = torch.cat(logits)
    y = torch.from_numpy(fs.success.astype(np.float32))
    out = {"val_bce": float(F.binary_cross_entropy_with_logits(logit, y))}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = classification_metrics(fs.success, torch.sigmoid(logit).numpy())
    out.update({f"val_{k}": m[k] for k in ("accuracy", "f1", "roc_auc", "pr_auc")})
    return out


def _outside_band(ds: DemoDataset, kinds: tuple[str, ...] | None, success: np.ndarray,
                  band: float) -> np.ndarray:
    """(N,) bool over ``ds.frame_set(kinds)``: False for failure frames whose oracle measure
    is below ``band`` x the task's success threshold."""
    eps = [e for e in ds.episodes if kinds is None or e.kind in kinds]
    if any(e.measures is None for e in eps) or "threshold" not in ds.task:
        raise DatasetError("ignore_band needs the simulator's measures and the task's "
                           "threshold; these demonstrations (recorded?) have none")
    measures = np.concatenate([np.asarray(e.measures, dtype=np.float64) for e in eps])
    near = ~success & (measures < band * float(ds.task["threshold"]))
    return ~near


def _training_frames(train: DemoDataset, cfg: TrainConfig, arch_name: str,
                     arch_cfg: ArchConfig) -> tuple[FrameSet, FrameSet, int]:
    """``(training frames, validation frames, frames ignored by the band)``, split by
    episode, with the progress targets ``cfg`` asks for; clear errors for a wrong frame
    size or too few frames, a warning for a lopsided share of successes."""
    s = arch_cfg.image_size
    if train.image_shape != (s, s, 3):
        raise DatasetError(f"architecture {arch_name!r} takes ({s}, {s}, 3) frames, the "
                           f"dataset has {train.image_shape}")
    fs = train.frame_set(cfg.kinds)
    if cfg.progress_target != "time":
        fs = dataclasses.replace(fs, progress=progress_targets(fs, cfg.progress_target))
    ignored = 0
    if cfg.ignore_band:
        keep = _outside_band(train, cfg.kinds, fs.success, cfg.ignore_band)
        ignored = int((~keep).sum())
        fs = fs.subset(keep)
    tr_mask, va_mask = split_by_episode(fs.episode, fs.success, cfg.val_fraction, cfg.seed)
    tr, va = fs.subset(tr_mask), fs.subset(va_mask)
    if len(tr) < 2:
        raise DatasetError(f"only {len(tr)} training frame(s) after the validation split")
    pos_rate = float(tr.success.mean())
    if pos_rate < 0.05 or pos_rate > 0.95:
        warnings.warn(f"{pos_rate:.1%} of the training frames are successes; consider "
                      "pos_weight='balanced'", RuntimeWarning, stacklevel=3)
    return tr, va, ignored


def _epoch(model: nn.Module, opt: torch.optim.Optimizer, tr: FrameSet, cfg: TrainConfig,
           pw: torch.Tensor | None, rng: np.random.Generator, gen: torch.Generator,
           start: float) -> tuple[dict[str, float], bool]:
    """One pass over the training frames: ``(its mean losses, whether the time limit
    stopped it)``."""
    model.train()
    sums, n_seen, timed_out = np.zeros(3), 0, False
    for frames, success, progress in Batches(tr, cfg.batch_size, shuffle=True, rng=rng):
        if cfg.augment:
            frames = augment_batch(frames, gen, pad=cfg.augment_shift)
        frames, success, progress = _on(model, frames, success, progress)
        loss, bce, mse = _loss(model, frames, success, progress, cfg, pw)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sums += np.array([loss.item(), bce, mse]) * len(frames)
        n_seen += len(frames)
        if cfg.max_minutes and time.perf_counter() - start > cfg.max_minutes * 60:
            timed_out = True
            break
    n = max(n_seen, 1)
    return {"train_loss": sums[0] / n, "train_bce": sums[1] / n, "train_mse": sums[2] / n}, \
        timed_out


def _fit(model: nn.Module, tr: FrameSet, va: FrameSet, cfg: TrainConfig,
         pw: torch.Tensor | None, desc: str, history: TrainHistory) -> None:
    """Train ``model`` epoch by epoch, recording each in ``history``, and leave it at its
    best validation epoch (early stopping by ``patience``, a time limit by
    ``max_minutes``)."""
    start = time.perf_counter()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    rng = np.random.default_rng(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    best_state, best_bce, stale = copy.deepcopy(model.state_dict()), math.inf, 0
    bn_frames = _bn_frames(tr, cfg.precise_bn_frames, cfg.seed)
    bar = tqdm(range(1, cfg.epochs + 1), desc=desc, disable=not cfg.progress_bar, leave=False)
    for epoch in bar:
        losses, timed_out = _epoch(model, opt, tr, cfg, pw, rng, gen, start)
        rec = {"epoch": float(epoch), **losses}
        if cfg.precise_bn:
            _recompute_bn_stats(model, bn_frames, cfg.batch_size)
        if len(va):
            rec.update(_validate(model, va, cfg.batch_size))
        rec["seconds"] = time.perf_counter() - start
        history.records.append(rec)
        bar.set_postfix({k.replace("val_", "v_"): f"{rec[k]:.3f}" for k in
                         ("train_loss", "val_bce", "val_accuracy", "val_f1") if k in rec})
        score = rec.get("val_bce", -float(epoch))  # no validation: keep the last epoch
        if score < best_bce - (cfg.min_delta if len(va) else 0.0):
            best_bce, best_state, stale = score, copy.deepcopy(model.state_dict()), 0
            history.best_epoch = epoch
        else:
            stale += 1
        if timed_out:
            history.stop_reason = f"time limit of {cfg.max_minutes} min"
            break
        if cfg.patience and stale >= cfg.patience:
            history.stop_reason = f"no better validation BCE in {cfg.patience} epochs"
            break
    else:
        history.stop_reason = f"all {cfg.epochs} epochs"
    bar.close()
    model.load_state_dict(best_state)
    model.eval()


def train_classifier(train: DemoDataset, arch: str | ArchConfig = "tcnn", *,
                     config: TrainConfig | None = None,
                     **overrides: Any) -> tuple[SuccessClassifier, TrainHistory]:
    """Train a success classifier on the frames of ``train``.

    Args:
        train: the task's training demonstrations (frames (N, S, S, 3) uint8 with success
            and progress labels per frame).
        arch: a name in :data:`ARCHITECTURES` or an :class:`ArchConfig`.
        config: hyperparameters; keyword ``overrides`` (``seed=1, epochs=5, ...``,
            any :class:`TrainConfig` field) replace single fields.

    Returns:
        The classifier at its best validation epoch (eval mode, metadata filled in:
        data hash, config, validation metrics) and the training history.
    """
    try:
        cfg = TrainConfig(**{**asdict(config or TrainConfig()), **overrides})
    except TypeError as exc:
        raise ConfigError(f"bad training option: {exc}") from None
    arch_name, arch_cfg = resolve_arch(arch)
    tr, va, ignored = _training_frames(train, cfg, arch_name, arch_cfg)
    device = torch_device()
    pw: torch.Tensor | None = None
    if cfg.pos_weight is not None:
        w = class_balance_weight(tr.success) if cfg.pos_weight == "balanced" else cfg.pos_weight
        pw = torch.tensor(float(w), device=device)
    history = TrainHistory()
    start = time.perf_counter()
    with _seeded(cfg.seed, cfg.num_threads):
        threads = torch.get_num_threads()  # the weights depend on it: recorded
        model = build_model(arch_cfg)  # contiguous: faster than channels_last to train here
        _fit(model.to(device), tr, va, cfg, pw, f"{train.task_name}/{arch_name}",
             history)
        model.to("cpu")  # saved and scored from the CPU
    history.seconds = time.perf_counter() - start
    best = history.records[history.best_epoch - 1] if history.best_epoch else {}
    metrics = {k: v for k, v in best.items() if k.startswith("val_")}
    train_config = {**asdict(cfg), "arch": arch_name, "ignored_frames": ignored,
                    "train_frames": len(tr),
                    "val_frames": len(va), "val_episodes": sorted(set(va.episode.tolist())),
                    "best_epoch": history.best_epoch, "epochs_run": len(history.records),
                    "stop_reason": history.stop_reason, "seconds": history.seconds,
                    "threads": threads}
    clf = SuccessClassifier.from_model(
        model, arch=arch_name, task=train.task, data_sha256=train.fingerprint(),
        train_config=train_config, metrics=metrics)
    return clf, history


def train_and_score(train: DemoDataset, test: DemoDataset, arch: str, path: Path,
                    scores: Path, train_data: Path, **options: Any) -> dict[str, Any]:
    """Train ``arch`` on ``train``, save it to ``path`` (recording ``train_data``, the file
    the demonstrations came from, for refinement), reload it from there and score the saved
    classifier on ``test``; the metrics (with ``train_s``) are written to ``scores`` and
    returned."""
    t0 = time.perf_counter()
    clf, _hist = train_classifier(train, arch, **options)
    clf.metadata["train_data"] = str(Path(train_data).resolve())
    train_s = time.perf_counter() - t0
    path.parent.mkdir(parents=True, exist_ok=True)
    clf.save(path)
    metrics = evaluate_classifier(SuccessClassifier.load(path), test)
    metrics["train_s"] = round(train_s, 1)
    metrics["train_threads"] = clf.metadata["train_config"]["threads"]
    write_json_atomic(scores, metrics)
    return metrics
