"""Classification metrics (scikit-learn) and the paper's Table 2 layout.

Metric names (keys of :func:`classification_metrics`):

* ``accuracy``, ``precision``, ``recall``, ``f1`` at the decision threshold;
* ``roc_auc``: area under the ROC curve;
* ``pr_auc``: area under the precision-recall curve as scikit-learn's
  ``average_precision_score``. The paper's authors reported this one as "AUC";
* ``brier``: mean squared error of the probabilities;
* ``ece``: expected calibration error over 10 equal-width probability bins.

A test set with one class only leaves the undefined ones (ROC AUC, PR-AUC, and precision or
recall where nothing is predicted or present) at NaN, with a warning.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from sklearn import metrics as skm

from visreward.io import write_text_atomic

if TYPE_CHECKING:
    from visreward.classifiers.api import SuccessClassifier
    from visreward.demos.dataset import DemoDataset

METRIC_NAMES = ("accuracy", "precision", "recall", "f1", "roc_auc", "pr_auc", "brier", "ece")

PAPER_TABLE2: dict[str, dict[str, dict[str, float]]] = {
    # task -> arch -> metric, from the paper's table of classifier results; its "AUC" is PR-AUC.
    "pendulum": {"cnn": dict(accuracy=1.0, precision=1.0, recall=1.0, f1=1.0, pr_auc=1.0),
                 "tcnn": dict(accuracy=1.0, precision=1.0, recall=1.0, f1=1.0, pr_auc=1.0)},
    "reacher": {"cnn": dict(accuracy=0.738, precision=0.970, recall=0.704, f1=0.816, pr_auc=0.962),
                "tcnn": dict(accuracy=0.872, precision=0.970, recall=0.872, f1=0.918,
                             pr_auc=0.982)},
    "pusher": {"cnn": dict(accuracy=0.990, precision=0.992, recall=0.994, f1=0.993, pr_auc=1.0),
               "tcnn": dict(accuracy=0.992, precision=0.994, recall=0.994, f1=0.994, pr_auc=1.0)},
    "fetch-reach": {"cnn": dict(accuracy=0.898, precision=0.908, recall=0.982, f1=0.943,
                                pr_auc=0.976),
                    "tcnn": dict(accuracy=0.948, precision=0.966, recall=0.975, f1=0.970,
                                 pr_auc=0.989)},
}
PAPER_TASK_ORDER = ("pendulum", "reacher", "pusher", "fetch-reach")


def expected_calibration_error(y_true: np.ndarray, prob: np.ndarray, n_bins: int = 10) -> float:
    """ECE: sum over equal-width bins of ``|mean(y) - mean(p)| * (bin count / N)``.

    Args:
        y_true: (N,) bool or {0, 1}.
        prob: (N,) probabilities in [0, 1]; ``p == 1`` falls in the last bin.
    """
    y = np.asarray(y_true, dtype=np.float64)
    p = np.asarray(prob, dtype=np.float64)
    if len(p) == 0:
        return math.nan
    bins = np.minimum((p * n_bins).astype(np.int64), n_bins - 1)
    ece = 0.0
    for b in range(n_bins):
        mask = bins == b
        if mask.any():
            ece += abs(y[mask].mean() - p[mask].mean()) * mask.mean()
    return float(ece)


def classification_metrics(y_true: np.ndarray, prob: np.ndarray,
                           threshold: float = 0.5) -> dict[str, float]:
    """All metrics of the module docstring for labels (N,) bool and probabilities (N,)."""
    y = np.asarray(y_true).astype(bool).ravel()
    p = np.asarray(prob, dtype=np.float64).ravel()
    if y.shape != p.shape:
        raise ValueError(f"labels {y.shape} and probabilities {p.shape} differ in shape")
    if len(y) == 0:
        raise ValueError("cannot compute metrics on an empty test set")
    pred = p >= threshold
    out: dict[str, float] = {
        "n": float(len(y)),
        "positive_rate": float(y.mean()),
        "accuracy": float(skm.accuracy_score(y, pred)),
    }
    undefined = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, fn in (("precision", skm.precision_score), ("recall", skm.recall_score),
                         ("f1", skm.f1_score)):
            out[name] = float(fn(y, pred, zero_division=np.nan))
    undefined += [k for k in ("precision", "recall", "f1") if math.isnan(out[k])]
    if y.all() or not y.any():
        out["roc_auc"] = out["pr_auc"] = math.nan
        undefined += ["roc_auc", "pr_auc"]
    else:
        out["roc_auc"] = float(skm.roc_auc_score(y, p))
        out["pr_auc"] = float(skm.average_precision_score(y, p))
    out["brier"] = float(skm.brier_score_loss(y, p, pos_label=True))
    out["ece"] = expected_calibration_error(y, p)
    if undefined:
        kind = "single-class" if (y.all() or not y.any()) else "degenerate"
        warnings.warn(f"{kind} test set ({int(y.sum())} of {len(y)} positive): "
                      f"{', '.join(undefined)} undefined, reported as NaN",
                      RuntimeWarning, stacklevel=2)
    return out


def evaluate_classifier(clf: SuccessClassifier, ds: DemoDataset, *,
                        kinds: Sequence[str] | None = None) -> dict[str, Any]:
    """Metrics of ``clf`` on every frame of ``ds`` (episodes of ``kinds``, default all).

    Returns the :func:`classification_metrics` keys plus ``progress_mae`` (models with a
    progress head), ``task``, ``arch``, ``episodes`` and ``data_sha256``.
    """
    fs = ds.frame_set(kinds)
    prob = clf.predict(fs.frames)
    out: dict[str, Any] = dict(classification_metrics(fs.success, prob, clf.threshold))
    if clf.has_progress:  # against the target the head was trained on
        from visreward.classifiers.data import progress_targets

        target = progress_targets(fs, clf.progress_target)
        out["progress_mae"] = float(np.abs(clf.predict_progress(fs.frames) - target).mean())
    out.update(task=ds.task_name, arch=clf.arch, episodes=len(np.unique(fs.episode)),
               data_sha256=ds.fingerprint())
    return out


def _mean_metrics(entry: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """One metrics dict, or the NaN-aware mean of several (e.g. one per seed)."""
    entries = [entry] if isinstance(entry, Mapping) else list(entry)
    out = {}
    for k in METRIC_NAMES:
        vals = [float(e[k]) for e in entries if k in e]
        finite = [v for v in vals if not math.isnan(v)]
        out[k] = float(np.mean(finite)) if finite else math.nan
    return out


def _fmt(v: float | None) -> str:
    return "–" if v is None or math.isnan(v) else f"{v:.3f}"


TABLE2_COLUMNS = (("accuracy", "ACC"), ("precision", "Precision"), ("recall", "Recall"),
                  ("f1", "F1"), ("roc_auc", "ROC AUC"), ("pr_auc", "PR-AUC"))


def table2_markdown(results: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown in the layout of the paper's classifier table.

    Args:
        results: task -> architecture -> metrics dict (or a list of them, averaged), e.g.
            ``{"reacher": {"cnn": evaluate_classifier(...), "tcnn": ..., "fast": ...}}``.

    Rows are tasks (paper order first) and their average; CNN and T-CNN column groups come
    side by side, then each other architecture (``fast``...) in its own group. Cells read
    ``ours (paper)`` where the paper reports a value; the paper's "AUC" is its PR-AUC.
    """
    tasks = [t for t in PAPER_TASK_ORDER if t in results]
    tasks += sorted(t for t in results if t not in PAPER_TASK_ORDER)
    archs = [a for a in ("cnn", "tcnn") if any(a in results[t] for t in tasks)]
    archs += sorted({a for t in tasks for a in results[t]} - set(archs))
    names = {"cnn": "CNN", "tcnn": "T-CNN"}
    head = ["Task"] + [f"{names.get(a, a)} {label}" for a in archs for _, label in TABLE2_COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    ours: dict[str, dict[str, list[float]]] = {a: {k: [] for k, _ in TABLE2_COLUMNS}
                                               for a in archs}
    paper: dict[str, dict[str, list[float]]] = {a: {k: [] for k, _ in TABLE2_COLUMNS}
                                                for a in archs}

    def cell(v: float, ref: float | None) -> str:
        return _fmt(v) if ref is None else f"{_fmt(v)} ({_fmt(ref)})"

    for t in tasks:
        row = [t]
        for a in archs:
            m = _mean_metrics(results[t][a]) if a in results[t] else {}
            ref = PAPER_TABLE2.get(t, {}).get(a, {})
            for k, _ in TABLE2_COLUMNS:
                v = m.get(k, math.nan)
                ours[a][k].append(v)
                if k in ref:
                    paper[a][k].append(ref[k])
                row.append(cell(v, ref.get(k)))
        lines.append("| " + " | ".join(row) + " |")
    avg = ["**Average**"]
    for a in archs:
        for k, _ in TABLE2_COLUMNS:
            vals = [v for v in ours[a][k] if not math.isnan(v)]
            mean = float(np.mean(vals)) if vals else math.nan
            refs = paper[a][k]
            avg.append(cell(mean, float(np.mean(refs)) if len(refs) == len(tasks) else None))
    lines.append("| " + " | ".join(avg) + " |")
    lines += ["", "Cells: ours (paper). The paper's \"AUC\" is the area under the "
              "precision-recall curve (average precision), so it is compared with PR-AUC; "
              "the paper reports no ROC AUC. Paper averages are shown only when every row "
              "has a paper value."]
    return "\n".join(lines) + "\n"


def write_table2(results: Mapping[str, Mapping[str, Any]], path: str | os.PathLike[str]) -> Path:
    """Write :func:`table2_markdown` of ``results`` to ``path`` (Markdown); returns the path."""
    path = Path(path)
    write_text_atomic(path, table2_markdown(results))
    return path
