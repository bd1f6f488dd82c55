"""Fixtures: synthetic datasets (a bright square means success) and tiny trained models."""

from __future__ import annotations

import pytest

from visreward.classifiers import SuccessClassifier, TrainHistory, train_classifier
from visreward.demos.dataset import DemoDataset

from .helpers import FAST_TRAIN, TINY_FAST, TINY_TCNN, make_dataset


@pytest.fixture(scope="session")
def train_ds() -> DemoDataset:
    return make_dataset(8, seed=1)


@pytest.fixture(scope="session")
def test_ds() -> DemoDataset:
    return make_dataset(4, seed=2)


@pytest.fixture(scope="session")
def tiny_tcnn(train_ds: DemoDataset) -> tuple[SuccessClassifier, TrainHistory]:
    return train_classifier(train_ds, TINY_TCNN, seed=0, **FAST_TRAIN)


@pytest.fixture(scope="session")
def tiny_fast(train_ds: DemoDataset) -> tuple[SuccessClassifier, TrainHistory]:
    return train_classifier(train_ds, TINY_FAST, seed=0, **FAST_TRAIN)
