"""The unit of work a backend runs: train, evaluate and record one run (picklable)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any


def execute_run(item: dict[str, Any]) -> dict[str, Any]:
    """Train (resuming from any checkpoint), evaluate and write ``result.json`` last.

    ``item``: ``spec`` (RunSpec dict), ``run_dir``, ``eval_episodes``, ``torch_threads``.
    A run whose ``result.json`` exists is returned as is, so no finished run is redone.
    """
    threads = int(item.get("torch_threads") or 1)
    os.environ.setdefault("OMP_NUM_THREADS", str(threads))
    import torch

    torch.set_num_threads(threads)
    from visreward.agents.evaluate import evaluate_run
    from visreward.agents.spec import RunSpec, write_json_atomic
    from visreward.agents.train import train_run

    run_dir = Path(item["run_dir"])
    done = run_dir / "result.json"
    if done.exists():
        import json

        return dict(json.loads(done.read_text()))
    spec = RunSpec.from_dict(item["spec"])
    (run_dir / "failed.json").unlink(missing_ok=True)
    try:
        train = train_run(spec, run_dir, resume=True)
        ev = evaluate_run(run_dir, int(item["eval_episodes"]), progress=False)
    except Exception as exc:
        from visreward.study.store import Store

        Store(Path(item["root"])).record_failure(spec.slug, exc)
        raise
    result = {
        "spec": spec.to_dict(),
        "slug": spec.slug,
        "train": train,
        "eval": {k: v for k, v in ev.items() if k not in ("versions", "git_commit")},
        "versions": ev["versions"],
        "digest": item.get("digest", ""),
        "git_commit": ev["git_commit"],
    }
    write_json_atomic(done, result)
    return result
