"""Task success classifiers: CNN, T-CNN and a fast variant, their training, metrics and files.

Public API::

    train_classifier(ds, "tcnn", seed=0) -> (SuccessClassifier, TrainHistory)
    evaluate_classifier(clf, test_ds) -> dict of metrics
    SuccessClassifier.load(path) / clf.save(path) / clf.predict(frames) -> (N,) float32
    ARCHITECTURES, ArchConfig, build_model, count_params_macs
    synthetic_dataset(n_episodes, length)  # a toy task for tests and smoke runs
"""

from __future__ import annotations

from visreward.classifiers.api import SuccessClassifier
from visreward.classifiers.checkpoint import FORMAT_NAME, FORMAT_VERSION, load_checkpoint
from visreward.classifiers.data import split_by_episode, synthetic_dataset
from visreward.classifiers.engines import ENGINES, make_engine
from visreward.classifiers.metrics import (
    METRIC_NAMES,
    classification_metrics,
    evaluate_classifier,
    expected_calibration_error,
)
from visreward.classifiers.models import (
    ARCHITECTURES,
    ArchConfig,
    build_model,
    count_params_macs,
)
from visreward.classifiers.train import TrainConfig, TrainHistory, train_classifier

__all__ = [
    "ARCHITECTURES",
    "ENGINES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "METRIC_NAMES",
    "ArchConfig",
    "SuccessClassifier",
    "TrainConfig",
    "TrainHistory",
    "build_model",
    "classification_metrics",
    "count_params_macs",
    "evaluate_classifier",
    "expected_calibration_error",
    "load_checkpoint",
    "make_engine",
    "split_by_episode",
    "synthetic_dataset",
    "train_classifier",
]
