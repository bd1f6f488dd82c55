"""Search spaces of ``visreward tune``: one YAML per algorithm, beside the hyperparameters
(``configs/hyperparams/search/<algo>.yaml``; format in the README there)."""

from __future__ import annotations

import copy
import difflib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from visreward.agents.algos import ALGORITHMS, check_hyperparams, hyperparams
from visreward.errors import ConfigError

KINDS = ("float", "int", "categorical")
SPECIAL = {"net_arch"}
"""Search keys that are not constructor arguments (``net_arch`` -> ``policy_kwargs``)."""


@dataclass(frozen=True)
class Dimension:
    """One hyperparameter's range.

    Attributes:
        name: the hyperparameter (or ``net_arch``).
        kind: ``float``, ``int`` or ``categorical``.
        low, high, log: a number's range.
        choices: a categorical's values, by the name a trial records (the value itself,
            as text, for a plain list).
        also: other hyperparameters that take the same value.
    """

    name: str
    kind: str
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    choices: tuple[tuple[str, Any], ...] = ()
    also: tuple[str, ...] = ()

    @classmethod
    def parse(cls, name: str, d: Any, where: str) -> Dimension:
        if not isinstance(d, dict):
            raise ConfigError(f"{where}: {name!r} must be a mapping with a 'type', got {d!r}")
        unknown = set(d) - {"type", "low", "high", "log", "choices", "also"}
        if unknown:
            raise ConfigError(f"{where}: {name!r} has unknown field(s) {sorted(unknown)}; "
                              f"allowed: type, low, high, log, choices, also")
        kind = d.get("type")
        if kind not in KINDS:
            raise ConfigError(f"{where}: {name!r} has type {kind!r}; allowed: {', '.join(KINDS)}")
        also = d.get("also", [])
        if not isinstance(also, list) or not all(isinstance(a, str) for a in also):
            raise ConfigError(f"{where}: {name!r}: 'also' must be a list of keys, got {also!r}")
        if kind == "categorical":
            raw = d.get("choices")
            if isinstance(raw, dict) and raw:
                choices = tuple((str(k), v) for k, v in raw.items())
            elif isinstance(raw, list) and raw:
                choices = tuple((str(v), v) for v in raw)
            else:
                raise ConfigError(f"{where}: {name!r} needs a non-empty list or mapping of "
                                  f"'choices', got {raw!r}")
            return cls(name, kind, choices=choices, also=tuple(also))
        low, high = d.get("low"), d.get("high")
        ok = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (low, high))
        if not ok or not low < high:  # type: ignore[operator]
            raise ConfigError(f"{where}: {name!r} needs numbers low < high, got {low!r}, {high!r}")
        log = bool(d.get("log", False))
        if log and low <= 0:  # type: ignore[operator]
            raise ConfigError(f"{where}: {name!r} is log-scaled: low must be > 0, got {low!r}")
        return cls(name, kind, float(low), float(high), log, also=tuple(also))  # type: ignore[arg-type]

    def sample(self, trial: Any) -> Any:
        """The value for an Optuna trial (a categorical's name is what the trial records)."""
        if self.kind == "float":
            return trial.suggest_float(self.name, self.low, self.high, log=self.log)
        if self.kind == "int":
            return trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log)
        name = trial.suggest_categorical(self.name, [c[0] for c in self.choices])
        return self.value_of(name)

    def value_of(self, recorded: Any) -> Any:
        """A recorded trial parameter as the hyperparameter's value."""
        if self.kind != "categorical":
            return recorded
        return dict(self.choices)[str(recorded)]

    def first(self) -> Any:
        return self.choices[0][1] if self.kind == "categorical" else self.low

    def encode(self, value: Any) -> Any:
        """The trial parameter that gives ``value`` (None when the range does not hold it)."""
        if self.kind == "categorical":
            return next((name for name, v in self.choices if v == value), None)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return value if ok and self.low <= value <= self.high else None


@dataclass(frozen=True)
class SearchSpace:
    """The dimensions one tuning samples, checked against the algorithm's hyperparameters."""

    algo: str
    dims: tuple[Dimension, ...]
    source: str

    @classmethod
    def load(cls, algo: str, path: str | Path | None = None,
             only: list[str] | None = None, engine: str = "sb3") -> SearchSpace:
        """The packaged space of ``algo`` (or the file ``path``), restricted to ``only``.
        Any key that is not a hyperparameter of ``algo`` on ``engine`` -> ConfigError."""
        ALGORITHMS.get(algo)
        if path is None:
            where = f"configs/hyperparams/search/{algo}.yaml"
            text = resources.files("visreward").joinpath(where).read_text()
        else:
            where = str(path)
            if not Path(path).is_file():
                raise ConfigError(f"search space {where!r} is not a readable file")
            text = Path(path).read_text()
        try:
            raw = yaml.safe_load(text) or {}
        except yaml.YAMLError as exc:
            raise ConfigError(f"search space {where!r} is not valid YAML ({exc})") from None
        if not isinstance(raw, dict) or not raw:
            raise ConfigError(f"search space {where!r} must map hyperparameters to ranges")
        dims = [Dimension.parse(str(k), v, where) for k, v in raw.items()]
        if only:
            names = [d.name for d in dims]
            bad = [k for k in only if k not in names]
            if bad:
                hints = [f"{k!r}" + (f" (did you mean {c[0]!r}?)" if (c := difflib.
                         get_close_matches(k, names, n=1)) else "") for k in bad]
                raise ConfigError(f"unknown search-space key(s) for {algo}: {', '.join(hints)}; "
                                  f"the space ({where}) has: {', '.join(names)}")
            dims = [d for d in dims if d.name in only]
        space = cls(algo, tuple(dims), where)
        space.check(engine)
        return space

    def check(self, engine: str) -> None:
        """Every key (and ``also`` key) a hyperparameter of the algorithm on ``engine``."""
        probe = {d.name: d.first() for d in self.dims}
        try:
            check_hyperparams(self.algo, self.apply({}, probe), engine)
        except ConfigError as exc:
            raise ConfigError(f"search space {self.source!r}: {exc}") from None

    def sample(self, trial: Any) -> dict[str, Any]:
        """The values of one trial, by dimension name."""
        return {d.name: d.sample(trial) for d in self.dims}

    def values_of(self, recorded: dict[str, Any]) -> dict[str, Any]:
        """A finished trial's recorded parameters as hyperparameter values."""
        by = {d.name: d for d in self.dims}
        return {k: by[k].value_of(v) if k in by else v for k, v in recorded.items()}

    def apply(self, base: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
        """``base`` hyperparameters updated by sampled ``values`` (``net_arch`` into
        ``policy_kwargs``; ``also`` keys given the same value)."""
        out = copy.deepcopy(base)
        by = {d.name: d for d in self.dims}
        for k, v in values.items():
            if k == "net_arch":
                kwargs = dict(out.get("policy_kwargs") or {})
                kwargs["net_arch"] = list(v)
                out["policy_kwargs"] = kwargs
            else:
                out[k] = v
            for a in by[k].also if k in by else ():
                out[a] = v
        return out

    def packaged(self, task: str) -> dict[str, Any]:
        """The trial parameters of the packaged entry of ``task``, for each dimension whose
        range holds its value (``net_arch`` only where the entry names one)."""
        params = hyperparams(self.algo, task)
        out = {}
        for d in self.dims:
            value = (params.get("policy_kwargs") or {}).get("net_arch") if d.name == "net_arch" \
                else params.get(d.name, 1 if d.name == "reward_scale" else None)
            if value is None:
                continue
            code = d.encode(value)
            if code is not None:
                out[d.name] = code
        return out

    def overrides(self, task: str, values: dict[str, Any]) -> dict[str, Any]:
        """The ``RunSpec.overrides`` of a trial: what differs from the packaged entry."""
        base = hyperparams(self.algo, task)
        full = self.apply(base, values)
        return {k: v for k, v in full.items() if base.get(k, object()) != v}
