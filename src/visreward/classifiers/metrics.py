"""Classification metrics (scikit-learn); the paper's Table 2 layout is in
:mod:`visreward.report.table2`.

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
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from visreward.classifiers.api import SuccessClassifier
    from visreward.demos.dataset import DemoDataset

METRIC_NAMES = ("accuracy", "precision", "recall", "f1", "roc_auc", "pr_auc", "brier", "ece")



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
    from sklearn import metrics as skm  # here: ~1.5 s of imports no training run needs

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
