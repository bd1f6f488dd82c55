"""A tuning folder's Optuna study: its database, its name, and Optuna itself."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

from visreward.errors import ConfigError, SetupError

STUDY_NAME = "tune"
"""The name of the one Optuna study in a tuning folder's ``tune.db``."""


def optuna_module() -> Any:
    """Optuna, quietened, or :class:`SetupError` saying how to install it."""
    try:
        import optuna
    except ImportError:
        raise SetupError("visreward tune needs Optuna: bash scripts/setup.sh "
                         "(or .venv/bin/pip install -e .)") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def storage_url(folder: Path) -> str:
    return f"sqlite:///{(folder / 'tune.db').resolve()}"


def open_study(folder: Path) -> Any:
    """The study of a tuning folder; ConfigError when it holds none."""
    optuna = optuna_module()
    if not (folder / "tune.db").is_file():
        raise ConfigError(f"{str(folder)!r} is not a tuning folder (no tune.db in it)")
    try:
        return optuna.load_study(study_name=STUDY_NAME, storage=storage_url(folder))
    except Exception as exc:  # a foreign or damaged database
        raise ConfigError(f"{str(folder / 'tune.db')!r} holds no visreward tuning "
                          f"({type(exc).__name__}: {exc})") from None
