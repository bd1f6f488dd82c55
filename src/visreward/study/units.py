"""The unit of work a backend runs: train, evaluate and record one run (picklable)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from visreward.study.work import RunItem

CLONES = "clones"
"""The folder of a study where its runs share their cloned actors
(:mod:`visreward.agents.clone_cache`)."""


def _locked(run_dir: Path, wait: float) -> Any:
    """The run folder's lock; when another process holds it, say so, then wait for it."""
    from visreward.locks import FolderLock, LockedError

    try:
        return FolderLock(run_dir, "run folder").acquire()
    except LockedError as exc:
        print(f"visreward: {exc}; waiting up to {wait / 3600:.0f} h", file=sys.stderr,
              flush=True)
    return FolderLock(run_dir, "run folder", wait=wait).acquire()


def execute_run(item: RunItem) -> dict[str, Any]:
    """Train (resuming from any checkpoint), evaluate and write ``result.json`` last.

    The worker first pins its threads and imports the driver's plugins
    (:meth:`~visreward.study.work.WorkItem.start`). The run folder is locked for the whole
    unit. A run whose ``result.json`` exists (and is sound) is returned as is, so no
    finished run is redone; a damaged one (e.g. zero bytes after a power loss) is kept aside
    and the run resumed.
    """
    item.start()  # XLA's threads before JAX's first import, for runs on sbx
    from visreward.agents.evaluate import evaluate_run
    from visreward.agents.spec import RunSpec
    from visreward.agents.train import train_run
    from visreward.errors import StoreError
    from visreward.io import read_json, write_json_atomic

    run_dir = Path(item.run_dir)
    spec = RunSpec.from_dict(item.spec)
    with _locked(run_dir, item.lock_wait):
        done = run_dir / "result.json"
        if done.exists():
            try:
                return dict(read_json(done))
            except StoreError:
                done.rename(run_dir / f"result.json.damaged-{time.strftime('%Y%m%d-%H%M%S')}")
        (run_dir / "failed.json").unlink(missing_ok=True)
        try:
            clones = None if item.root is None else Path(item.root) / CLONES
            train = train_run(spec, run_dir, resume=True, demos=item.demos, clone_cache=clones)
            ev = evaluate_run(run_dir, item.eval_episodes, progress=False)
        except Exception as exc:
            from visreward.study.store import Store

            if item.root is not None:
                Store(Path(item.root)).record_failure(spec.slug, exc)
            raise
        result = {
            "spec": spec.to_dict(),
            "slug": spec.slug,
            "train": train,
            "eval": {k: v for k, v in ev.items()
                     if k not in ("versions", "git_commit", "plugins")},
            "versions": ev["versions"],
            "plugins": ev.get("plugins", []),
            "digest": item.digest,
            "git_commit": ev["git_commit"],
        }
        write_json_atomic(done, result)
        return result
