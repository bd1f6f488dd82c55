"""RL training engines: the same algorithms and hyperparameter YAMLs on SB3 or SBX.

* ``sb3``: stable-baselines3 (PyTorch), the paper's library.
* ``sbx``: SBX (``sbx-rl``), stable-baselines3's algorithms in JAX, with SB3's API,
  VecEnvs, callbacks, replay buffers and ``save``/``load``; its networks are jit-compiled,
  which makes the RL update several times cheaper on a CPU.

Everything that differs between the two is handled here, once:

* the class of an algorithm (:meth:`Engine.algo_class`), imported lazily, so a run on SB3
  never imports JAX;
* hyperparameter keys an engine names differently (:data:`Engine.renames`) or does not
  implement (:data:`Engine.unsupported`, refused by name before any work; SBX's
  off-policy algorithms accept ``use_sde`` but ignore it, so it is refused there);
* the engine's threads (:meth:`Engine.set_threads`): XLA's CPU thread pool is set by an
  environment variable that must be in place before JAX is imported.
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass, field
from typing import Any

from visreward.errors import ConfigError, SetupError
from visreward.registry import Registry


@dataclass(frozen=True)
class AlgoSpec:
    """A registered algorithm: its name (each engine's class is its upper-case form) and
    whether it learns off-policy from a replay buffer."""

    name: str
    off_policy: bool


ALGORITHMS: Registry[AlgoSpec] = Registry("algorithm")
for _a in (AlgoSpec("ddpg", True), AlgoSpec("td3", True), AlgoSpec("sac", True),
           AlgoSpec("ppo", False)):
    ALGORITHMS.register(_a.name, _a)


@dataclass(frozen=True)
class Engine:
    """A library that trains the registered algorithms.

    Attributes:
        name: registry key (``sb3``, ``sbx``).
        module: the Python package holding the algorithm classes (``DDPG``, ``TD3``, ...).
        install: how to install it, for the error when it is missing.
        renames: ``{visreward key: engine key}`` for hyperparameters it names differently.
        unsupported: ``{"off_policy"|"on_policy": {key: default}}``: keys the engine does not
            implement for that kind of algorithm; a value other than the default is refused.
        classes: ``{algorithm: "module:Class"}``: visreward's subclass to use instead of the
            module's own (SBX's SAC: :mod:`visreward.agents.sbx_sac`).
    """

    name: str
    module: str
    install: str
    renames: dict[str, str] = field(default_factory=dict)
    unsupported: dict[str, dict[str, Any]] = field(default_factory=dict)
    classes: dict[str, str] = field(default_factory=dict)

    def algo_class(self, algo: str) -> Any:
        """The engine's class of registered algorithm ``algo`` (``sac`` -> ``SAC``)."""
        ALGORITHMS.get(algo)
        try:
            mod = importlib.import_module(self.module)
        except ImportError as exc:
            raise SetupError(
                f"engine {self.name!r} needs {self.module} ({exc}); install it with: "
                f"{self.install}"
            ) from None
        if self.name == "sbx":
            enable_jax_compile_cache()
        if algo in self.classes:
            module, name = self.classes[algo].split(":")
            return getattr(importlib.import_module(module), name)
        return getattr(mod, algo.upper())

    def translate(self, algo: str, params: dict[str, Any]) -> dict[str, Any]:
        """``params`` in the engine's names; :class:`ConfigError` naming every key the
        engine does not implement for ``algo`` (set to other than its default)."""
        kind = "off_policy" if ALGORITHMS.get(algo).off_policy else "on_policy"
        bad = [
            f"{k}={params[k]!r}"
            for k, default in self.unsupported.get(kind, {}).items()
            if k in params and params[k] != default
        ]
        if bad:
            raise ConfigError(
                f"engine {self.name!r} does not implement {', '.join(bad)} for {algo}; "
                f"remove it or use engine 'sb3'"
            )
        return {self.renames.get(k, k): v for k, v in params.items()}

    def set_threads(self, threads: int) -> None:
        """Cap the engine's CPU threads (so N workers do not oversubscribe the cores)."""
        if self.name == "sbx":
            set_xla_threads(threads)


def set_xla_threads(threads: int) -> None:
    """XLA's CPU threads: one thread runs ops inline (no Eigen pool), N > 1 caps the pool.
    Takes effect only before JAX is first imported in the process; a flag already in
    ``XLA_FLAGS`` (set by the user) is kept."""
    from visreward.devices import hold_jax_to_cpu

    hold_jax_to_cpu()
    flags = os.environ.get("XLA_FLAGS", "")
    if "intra_op_parallelism_threads" in flags:
        return
    extra = f"--xla_cpu_multi_thread_eigen={'false' if threads <= 1 else 'true'} "
    extra += f"intra_op_parallelism_threads={max(1, threads)}"
    os.environ["XLA_FLAGS"] = f"{flags} {extra}".strip()


COMPILE_CACHE_ENV = "VISREWARD_JAX_CACHE"
"""Folder of JAX's persistent compilation cache (default ``~/.cache/visreward/jax``);
``off`` turns it off."""


def enable_jax_compile_cache() -> None:
    """JAX's persistent compilation cache: an update jitted by one run is loaded, not
    compiled again, by every later run of the same networks and batch shapes (on any
    process; JAX keys each entry by the program, its shapes, the backend and JAX's
    version). The same compiled program runs, so a run computes what it did; only the
    compile time goes (3-12 s a run, docs/results/speed.md)."""
    where = os.environ.get(COMPILE_CACHE_ENV, "")
    if where.lower() == "off":
        return
    import jax

    if getattr(jax.config, "jax_compilation_cache_dir", None):  # the user's, or set already
        return
    folder = where or os.path.join(os.path.expanduser("~"), ".cache", "visreward", "jax")
    jax.config.update("jax_compilation_cache_dir", folder)
    if "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS" not in os.environ:  # else the user's
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


def pin_worker_threads(threads: int) -> None:
    """A worker process's CPU threads: OpenMP, XLA (before JAX is first imported) and
    PyTorch, so that N workers do not oversubscribe the cores."""
    os.environ.setdefault("OMP_NUM_THREADS", str(threads))
    set_xla_threads(threads)
    import torch

    torch.set_num_threads(threads)


ENGINES: Registry[Engine] = Registry("engine")
ENGINES.register("sb3", Engine("sb3", "stable_baselines3", ".venv/bin/pip install -e ."))
ENGINES.register(
    "sbx",
    Engine(
        "sbx",
        "sbx",
        "bash scripts/setup.sh (or .venv/bin/pip install -e '.[sbx]')",
        unsupported={
            # SBX's SAC/TD3/DDPG take these but do not use them (gSDE is not implemented)
            "off_policy": {"use_sde": False, "sde_sample_freq": -1, "use_sde_at_warmup": False},
        },
        classes={"sac": "visreward.agents.sbx_sac:SAC"},
    ),
)
DEFAULT_ENGINE = "sb3"


def get_engine(name: str) -> Engine:
    return ENGINES.get(name)
