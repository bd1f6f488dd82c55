"""The local backend's process pool: real spawned workers, each pinned to its own core."""

import os

import pytest

from visreward.study.backends import LocalBackend, threads_per_worker


def _cores(item):
    """Each worker's pid and cores, once every worker of the pool has taken an item (a
    rendezvous on files: a slow spawn cannot leave one worker to take every item)."""
    import time
    from pathlib import Path

    rendezvous = Path(item["dir"])
    (rendezvous / str(os.getpid())).touch()
    deadline = time.monotonic() + 300
    while len(list(rendezvous.iterdir())) < item["workers"] and time.monotonic() < deadline:
        time.sleep(0.05)
    return {"pid": os.getpid(), "cores": sorted(os.sched_getaffinity(0))}


def _run(workers, n, tmp_path):
    out, rendezvous = [], tmp_path / f"rendezvous-{workers}"
    rendezvous.mkdir()
    items = [{"dir": str(rendezvous), "workers": workers} for _ in range(n)]
    LocalBackend(workers).run(_cores, items,
                              lambda kind, item, p: out.append(p) if kind == "done" else None)
    return out


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs 2 cores")
def test_two_workers_get_a_core_each_and_one_worker_all(all_cores, tmp_path):
    mine = all_cores
    two = _run(2, 4, tmp_path)
    by_pid = {r["pid"]: tuple(r["cores"]) for r in two}
    assert len(by_pid) == 2
    assert all(len(c) == 1 for c in by_pid.values())
    assert len(set(by_pid.values())) == 2  # distinct cores
    assert all(c[0] in mine for c in by_pid.values())
    assert all(r["cores"] == mine for r in _run(1, 2, tmp_path))  # a single worker is left unpinned


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs 2 cores")
def test_threads_follow_the_cores_this_process_may_run_on(all_cores):
    """Under ``taskset`` (or a container's cpuset, or a pinned test worker) a worker's
    threads are sized to the cores it may use, not to every core of the machine."""
    assert threads_per_worker(1) == len(all_cores)
    os.sched_setaffinity(0, {all_cores[0]})
    assert threads_per_worker(1) == 1 and threads_per_worker(2) == 1
