"""Hyperparameter search for the oracle baselines (and any run): ``visreward tune``, an
Optuna study whose trials are ordinary run folders (see :mod:`visreward.tune.runner`)."""

from visreward.tune.runner import TuneConfig, tune
from visreward.tune.space import Dimension, SearchSpace

__all__ = ["Dimension", "SearchSpace", "TuneConfig", "tune"]
