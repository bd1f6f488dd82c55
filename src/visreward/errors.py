"""Errors raised for bad user input.

Every error the user can cause derives from :class:`VisrewardError`, so a CLI or a
caller can catch one type. ``assert`` is kept for internal invariants only.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class VisrewardError(Exception):
    """Base class of every error caused by bad input or a bad installation."""


class UnknownNameError(VisrewardError, KeyError):
    """A registry lookup failed; the message names the closest valid key."""

    def __init__(self, kind: str, name: str, allowed: Iterable[str]) -> None:
        allowed = sorted(allowed)
        close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.0)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        self.kind, self.name, self.allowed = kind, name, allowed
        msg = f"unknown {kind} {name!r}.{hint} Allowed: {', '.join(allowed)}."
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would otherwise repr() the message
        return str(self.args[0])


class ConfigError(VisrewardError, ValueError):
    """A configuration value or file is malformed."""


class DatasetError(VisrewardError):
    """A demonstration file is missing, truncated, foreign or of another version."""


class CheckpointError(VisrewardError):
    """A classifier checkpoint is corrupt, foreign, or does not match its use."""


class CheckpointMismatch(VisrewardError):
    """A run's checkpoint is whole but cannot resume this run (it was written by another
    kind of run: e.g. it lacks the demonstrations or the refinement state this one needs).
    A ``load`` callback of :func:`visreward.agents.checkpoints.load_latest` raises it; the
    resume stops with it instead of setting the checkpoint aside as damaged and starting
    over."""


class SetupError(VisrewardError):
    """The installation cannot run visreward (e.g. an incompatible MuJoCo)."""


class PluginError(VisrewardError):
    """A plugin (``--plugin``, ``VISREWARD_PLUGINS``, a study's ``plugins:``, an entry point)
    cannot be found or fails to import; the message names it and the import error."""


class StoreError(VisrewardError):
    """A stored file (result, checkpoint, lock) is damaged, locked, or not what it claims."""


class WorkFailed(VisrewardError):
    """Every work unit of a command failed (e.g. all of a tune's trials): the command
    exits non-zero; the message names the failures."""


def warn(msg: str) -> None:
    """Print ``visreward: warning: msg`` to stderr (a problem that does not stop the work)."""
    import sys

    print(f"visreward: warning: {msg}", file=sys.stderr)
