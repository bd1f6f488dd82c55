"""Agents: SB3 algorithm factory, hyperparameters, training runs and evaluation."""

from visreward.agents.algos import ALGORITHMS, build_model, hyperparams, parse_overrides
from visreward.agents.spec import RunSpec

__all__ = ["ALGORITHMS", "RunSpec", "build_model", "hyperparams", "parse_overrides"]
