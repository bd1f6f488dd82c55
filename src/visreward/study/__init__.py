"""Studies: a grid of runs on a local pool or Ray, a resumable store, the report."""

from visreward.study.config import PRESETS, StudyConfig, load_config, parse_config
from visreward.study.runner import (
    StudyFailed,
    current_results,
    dry_run,
    run_study,
    study_status,
)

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
