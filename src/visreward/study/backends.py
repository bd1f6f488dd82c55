"""Backends run study units: a local process pool or Ray tasks, behind one interface."""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol

from visreward.errors import ConfigError, SetupError

Event = Callable[[str, Any, Any], None]
"""on_event(kind, item, payload): kind is "running", "done" (payload: result) or
"failed" (payload: the exception)."""


class Backend(Protocol):
    def run(
        self,
        fn: Callable[[Any], dict[str, Any]],
        items: Sequence[Any],
        on_event: Event,
    ) -> None: ...


def usable_cores() -> int:
    """The cores this process may run on: its CPU affinity (``taskset``, a container's
    cpuset, a test worker's pin) where the platform has one, else every core."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def threads_per_worker(workers: int) -> int:
    """Torch threads per worker so that N workers do not oversubscribe the cores."""
    return max(1, usable_cores() // max(workers, 1))


_STARTED: Any = None
"""In a pool worker: the queue on which it tells the driver which item really started."""


def _die_with_parent(parent: int) -> None:
    """Make this worker end when the driver ends, even by ``kill -9`` (which gives the
    driver no chance to stop its pool): Linux's parent-death signal, and on any platform
    a thread that exits once the parent is gone."""
    import ctypes
    import signal
    import threading
    import time

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    if os.getppid() != parent:  # the driver died before the signal was armed
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="die-with-parent").start()


def pin_to_core(index: int, workers: int) -> set[int] | None:
    """Pin this process, the ``index``-th of ``workers`` > 1, to its own share of the cores
    it may run on (as many as :func:`threads_per_worker` gives it threads); the cores, or
    None when left unpinned.

    A worker's thread caps (PyTorch, OpenMP, XLA) do not hold JAX to its share: its
    dispatch runs beside the Python thread, so an SBX worker capped at one XLA thread used
    ~1.4 cores, and 2 such workers on 2 cores trained no faster than 1
    (``benchmarks/study_workers.py``). Cores of their own end that oversubscription."""
    if workers <= 1 or not hasattr(os, "sched_setaffinity"):
        return None
    cores = sorted(os.sched_getaffinity(0))
    if workers > len(cores):
        return None  # more workers than cores: the kernel shares them out
    k = len(cores) // workers
    mine = set(cores[(index % workers) * k:(index % workers + 1) * k])
    os.sched_setaffinity(0, mine)
    return mine


def _init_worker(parent: int, started: Any, counter: Any = None, workers: int = 1) -> None:
    global _STARTED
    _die_with_parent(parent)
    _STARTED = started
    if counter is not None:
        with counter.get_lock():
            index = counter.value
            counter.value += 1
        pin_to_core(index, workers)


def _announce_and_run(
    fn: Callable[[Any], dict[str, Any]], index: int, item: Any
) -> dict[str, Any]:
    """Tell the parent that this item really started (a pool marks a future "running" as
    soon as it is queued for a worker, one ahead of the free workers), then run it."""
    _STARTED.put(index)
    return fn(item)


class LocalBackend:
    """One run per process in a pool of ``workers`` (spawned: no GL state is inherited).
    The workers end with the driver, even when it is killed with ``kill -9``. With 2 or
    more workers and no more workers than cores, each worker is pinned to its own core
    (:func:`pin_to_core`)."""

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise ConfigError(f"workers must be >= 1, got {workers}")
        self.workers = workers

    def run(
        self,
        fn: Callable[[Any], dict[str, Any]],
        items: Sequence[Any],
        on_event: Event,
    ) -> None:
        if not items:
            return
        ctx = mp.get_context("spawn")
        started = ctx.Queue()
        with ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=ctx,
            initializer=_init_worker,
            initargs=(os.getpid(), started, ctx.Value("i", 0), self.workers),
        ) as pool:
            futures: dict[Future[dict[str, Any]], Any] = {
                pool.submit(_announce_and_run, fn, i, it): it for i, it in enumerate(items)
            }
            pending = set(futures)
            while pending:
                finished, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
                while True:
                    try:
                        index = started.get_nowait()
                    except queue.Empty:
                        break
                    on_event("running", items[index], None)
                for f in finished:
                    exc = f.exception()
                    if exc is None:
                        on_event("done", futures[f], f.result())
                    else:
                        on_event("failed", futures[f], exc)


class RayBackend:
    """Each run a Ray task with its resources, retried by Ray if its worker or node dies.

    Results are written by the task into the study folder, which must be on storage that
    every node sees (e.g. an NFS mount given as ``--out``).
    """

    def __init__(
        self,
        address: str | None = None,
        num_cpus: float = 1,
        num_gpus: float = 0,
        max_retries: int = 2,
        init_kwargs: dict[str, Any] | None = None,
    ) -> None:
        try:
            import ray
        except ImportError:
            raise SetupError(
                "the ray backend needs Ray: .venv/bin/pip install -e '.[ray]'"
            ) from None
        self.ray = ray
        self.options = {"num_cpus": num_cpus, "num_gpus": num_gpus, "max_retries": max_retries}
        if not ray.is_initialized():
            ray.init(address=address, **(init_kwargs or {}))

    def run(
        self,
        fn: Callable[[Any], dict[str, Any]],
        items: Sequence[Any],
        on_event: Event,
    ) -> None:
        ray = self.ray
        remote = ray.remote(**self.options)(fn)
        refs = {remote.remote(it): it for it in items}
        for it in items:
            on_event("running", it, None)
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                try:
                    on_event("done", refs[ref], ray.get(ref))
                except Exception as exc:  # a task error, after Ray's retries
                    on_event("failed", refs[ref], exc)


def make_backend(
    name: str,
    workers: int = 1,
    address: str | None = None,
    resources: dict[str, float] | None = None,
    max_retries: int = 2,
    init_kwargs: dict[str, Any] | None = None,
) -> Backend:
    res = resources or {}
    if name == "local":
        return LocalBackend(workers)
    if name == "ray":
        return RayBackend(
            address, res.get("num_cpus", 1), res.get("num_gpus", 0), max_retries, init_kwargs
        )
    raise ConfigError(f"unknown backend {name!r}; allowed: local, ray")
