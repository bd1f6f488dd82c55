"""The typed work items that the backends (:mod:`visreward.study.backends`) hand to worker
processes: a study's run, a tuning's validation run (:class:`RunItem`) and a tuning's
trial (:class:`TrialItem`). Each is a frozen, picklable dataclass; what every one carries
is in :class:`WorkItem`, and :meth:`WorkItem.start` is the first thing a worker does."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

LOCK_WAIT_S = 24 * 3600.0
"""How long a run waits for its run folder's lock: a Ray retry on a node whose first
attempt is still alive waits for it, then finds its result, instead of training beside it."""


def driver_plugins() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(plugins, plugin_path)``: the fields that make a worker load this process's plugins
    (canonical names, in load order, and the folders the module plugins were found in,
    which a worker started elsewhere, e.g. by a Ray node, may lack)."""
    from visreward.plugins import for_workers

    found = for_workers()
    return tuple(found["plugins"]), tuple(found["plugin_path"])


@dataclass(frozen=True)
class WorkItem:
    """What every work item carries.

    Attributes:
        threads: CPU threads of the worker (OpenMP, XLA, PyTorch).
        plugins, plugin_path: the driver's plugins (:func:`driver_plugins`).
        command: the command line that made the work, recorded in each run's config.
    """

    threads: int = 1
    plugins: tuple[str, ...] = ()
    plugin_path: tuple[str, ...] = ()
    command: tuple[str, ...] | None = None

    def start(self) -> None:
        """In the worker, before anything reads a registry: pin the threads (XLA's before
        JAX is first imported) and import the driver's plugins."""
        from visreward.agents.engines import pin_worker_threads
        from visreward.plugins import load_plugins

        pin_worker_threads(self.threads)
        load_plugins(self.plugins, source="work item", search_path=self.plugin_path)

    @property
    def argv(self) -> list[str] | None:
        return None if self.command is None else list(self.command)


@dataclass(frozen=True)
class RunItem(WorkItem):
    """Train (or resume) one run folder and evaluate it.

    Attributes:
        spec: the run's :class:`~visreward.agents.spec.RunSpec` as a dict.
        run_dir: its folder.
        eval_episodes: its test episodes.
        root: the study folder whose store records a failure (``None``: not a study's).
        digest: the study's digest of the run, written into ``result.json``.
        demos: the study's training demonstrations, for runs that read demonstrations
            (not part of the run's identity).
        arm: a validation run's arm (``packaged`` or ``tuned``).
        lock_wait: seconds to wait for the run folder's lock.
    """

    spec: dict[str, Any] = field(default_factory=dict)
    run_dir: str = ""
    eval_episodes: int = 0
    root: str | None = None
    digest: str = ""
    demos: str | None = None
    arm: str = ""
    lock_wait: float = LOCK_WAIT_S


@dataclass(frozen=True)
class TrialItem(WorkItem):
    """One trial of a tuning.

    Attributes:
        config: the tuning's :class:`~visreward.tune.runner.TuneConfig` as a dict.
        folder: the tuning folder (its Optuna database).
        sampler_seed: the seed of this trial's sampler.
    """

    config: dict[str, Any] = field(default_factory=dict)
    folder: str = ""
    sampler_seed: int = 0
