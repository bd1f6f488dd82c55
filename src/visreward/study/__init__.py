"""Studies: a grid of runs on a local pool or Ray, a resumable store, the report."""

from typing import Any

from visreward.study.config import PRESETS, StudyConfig, load_config, parse_config

_RUNNER = ("StudyFailed", "current_results", "dry_run", "run_study", "study_status")
"""Imported from :mod:`visreward.study.runner` on first use: the runner pulls in the agents
(SB3, PyTorch), which a config's check or the CLI's help does not need."""


def __getattr__(name: str) -> Any:
    if name in _RUNNER:
        from visreward.study import runner

        return getattr(runner, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "PRESETS",
    "StudyConfig",
    "StudyFailed",
    "current_results",
    "dry_run",
    "load_config",
    "parse_config",
    "run_study",
    "study_status",
]
