"""Metrics and the Table 2 writer."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from visreward.classifiers import classification_metrics, expected_calibration_error
from visreward.report.table2 import table2_markdown, write_table2


def test_perfect_and_known_values() -> None:
    y = np.array([0, 0, 1, 1], dtype=bool)
    m = classification_metrics(y, np.array([0.1, 0.4, 0.6, 0.9]))
    assert m["accuracy"] == m["precision"] == m["recall"] == m["f1"] == 1.0
    assert m["roc_auc"] == m["pr_auc"] == 1.0
    assert m["brier"] == pytest.approx((0.01 + 0.16 + 0.16 + 0.01) / 4)
    m = classification_metrics(y, np.array([0.6, 0.4, 0.6, 0.3]))
    assert m["accuracy"] == 0.5 and m["precision"] == 0.5 and m["recall"] == 0.5


def test_ece() -> None:
    y = np.array([1, 0, 1, 1])
    assert expected_calibration_error(y, np.ones(4)) == pytest.approx(0.25)
    assert expected_calibration_error(np.array([1, 0]), np.array([0.5, 0.5])) == 0.0


def test_single_class_gives_nan_with_warning() -> None:
    with pytest.warns(RuntimeWarning, match="single-class"):
        m = classification_metrics(np.zeros(5, bool), np.full(5, 0.2))
    assert math.isnan(m["roc_auc"]) and math.isnan(m["pr_auc"])
    assert m["accuracy"] == 1.0


def test_bad_metric_inputs() -> None:
    with pytest.raises(ValueError):
        classification_metrics(np.zeros(3, bool), np.zeros(4))
    with pytest.raises(ValueError):
        classification_metrics(np.zeros(0, bool), np.zeros(0))


def test_table2(tmp_path: Path) -> None:
    m = dict(accuracy=0.9, precision=0.8, recall=0.7, f1=0.75, roc_auc=0.95, pr_auc=0.97)
    results = {"reacher": {"cnn": m, "tcnn": [m, {**m, "accuracy": 0.7}], "fast": m},
               "pendulum": {"cnn": m, "tcnn": m}}
    text = table2_markdown(results)
    lines = text.splitlines()
    assert lines[0].startswith("| Task | CNN ACC") and "T-CNN ACC" in lines[0]
    assert "fast ACC" in lines[0]
    assert lines[2].startswith("| pendulum") and lines[3].startswith("| reacher")
    assert "0.900 (0.738)" in lines[3]  # ours (paper) for reacher CNN accuracy
    assert "0.800 (0.872)" in lines[3]  # the mean over two T-CNN seeds
    assert lines[4].startswith("| **Average**")
    out = write_table2(results, tmp_path / "t2.md")
    assert out.read_text() == text


def test_table2_metrics_match_values_computed_by_hand() -> None:
    """Issue 26: pinned to a count done by hand, so a wrong metric fails here.

    Scores (label): 0.9 (1), 0.8 (1), 0.3 (1), 0.6 (0), 0.2 (0), 0.1 (0), 0.55 (1), 0.7 (0).
    At 0.5: TP 3 (0.9, 0.8, 0.55), FN 1 (0.3), FP 2 (0.6, 0.7), TN 2 (0.2, 0.1).
    ROC AUC: of the 16 (positive, negative) pairs the positive scores higher in 4 + 4 + 2 + 2.
    PR-AUC (average precision): ranked 0.9 P, 0.8 P, 0.7 N, 0.6 N, 0.55 P, 0.3 P, ...; each
    positive adds a quarter of recall at its precision: 1, 1, 3/5, 4/6.
    """
    y = np.array([1, 1, 1, 0, 0, 0, 1, 0], dtype=bool)
    p = np.array([0.9, 0.8, 0.3, 0.6, 0.2, 0.1, 0.55, 0.7])
    m = classification_metrics(y, p)
    assert m["accuracy"] == pytest.approx(5 / 8)
    assert m["precision"] == pytest.approx(3 / 5)
    assert m["recall"] == pytest.approx(3 / 4)
    assert m["f1"] == pytest.approx(2 * (3 / 5) * (3 / 4) / (3 / 5 + 3 / 4))
    assert m["roc_auc"] == pytest.approx(12 / 16)
    assert m["pr_auc"] == pytest.approx((1 + 1 + 3 / 5 + 4 / 6) / 4)
    assert m["brier"] == pytest.approx(1.6425 / 8)
