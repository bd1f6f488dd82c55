"""Refinement modes and their settings."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from visreward.errors import ConfigError, UnknownNameError

REFINE_MODES = ("off", "vice", "query")
"""``off``: the paper's fixed classifier; ``vice``: policy frames as negatives; ``query``:
the highest-P policy frames labelled by a :class:`~visreward.refine.Labeller`."""


def check_refine_mode(mode: Any) -> str:
    """``mode`` when it is a refinement mode, else an error naming the closest one."""
    if not isinstance(mode, str) or mode not in REFINE_MODES:
        raise UnknownNameError("refine mode", str(mode), REFINE_MODES)
    return mode


@dataclass(frozen=True)
class RefineSettings:
    """How a refinement round trains the classifier's success tail.

    Attributes:
        updates: gradient steps per round.
        batch_size: embeddings per step, half positives and half negatives.
        lr: Adam learning rate (the optimiser's moments carry over between rounds).
        mixup: Beta(alpha, alpha) mixup of embeddings and labels within a batch (0: none).
        label_smoothing: labels become ``y (1 - e) + e / 2``.
        window: the most recent visited steps that ``vice`` draws its negatives from.

    Mixup and label smoothing are off by default, chosen by measurement
    (``experiments/refine_regularisers.py``, see the README): on Fetch both compress the
    success logit, so that refining *raised* P on the policy's own frames, its negatives
    (0.026 to 0.123 over 4 rounds with both) and cut the reward's grading toward the goal
    (visual-logit's approach gain 0.549 to 0.134); without them P on those frames fell to
    0.006 and the gain held (0.554).
    """

    updates: int = 50
    batch_size: int = 128
    lr: float = 3e-4
    mixup: float = 0.0
    label_smoothing: float = 0.0
    window: int = 20_000

    def __post_init__(self) -> None:
        if self.updates < 1 or self.batch_size < 4 or self.window < 1:
            raise ConfigError(f"refinement needs updates >= 1, batch_size >= 4 and window >= 1, "
                              f"got {self}")
        if not (self.lr > 0 and self.mixup >= 0 and 0 <= self.label_smoothing < 1):
            raise ConfigError(f"refinement needs lr > 0, mixup >= 0 and label_smoothing in "
                              f"[0, 1), got {self}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_options(cls, options: Any) -> RefineSettings:
        """The defaults with ``options`` (a mapping of some of the fields) applied; an
        unknown key or a bad value gets one :class:`ConfigError` naming what is allowed.

        >>> RefineSettings.from_options({"updates": 200}).updates
        200
        """
        import difflib

        if not isinstance(options, dict):
            raise ConfigError(f"refine options must be a mapping, got {options!r}")
        known = [f.name for f in fields(cls)]
        for key in options:
            if key not in known:
                close = difflib.get_close_matches(str(key), known, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(f"unknown refine option {key!r}{hint}; the options are "
                                  f"{', '.join(known)}")
        types = {"updates": int, "batch_size": int, "window": int}
        for key, value in options.items():
            want = types.get(key, float)
            ok = isinstance(value, int) if want is int else isinstance(value, (int, float))
            if isinstance(value, bool) or not ok:
                kind = "an integer" if want is int else "a number"
                raise ConfigError(f"refine option {key} must be {kind}, got {value!r}")
        return cls(**options)
