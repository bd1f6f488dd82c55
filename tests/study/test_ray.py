"""The Ray backend on the session's two-node cluster, started with the guide's own commands
(``tests/conftest.py``'s ``ray_cluster``); the guide's study command runs a tiny study on it
(budgets shrunk with ``--override``s, its ``/shared/`` folder a temporary one)."""

import os
import shlex
from pathlib import Path

import pytest

from tests.conftest import sh

pytestmark = pytest.mark.e2e  # the second tier of scripts/test.sh

ray = pytest.importorskip("ray", reason="the ray extra is installed by scripts/setup.sh")

def test_the_guide_starts_two_nodes(ray_cluster):
    alive = [n for n in ray.nodes() if n["Alive"]]
    assert len(alive) == 2


def dies_once(item):
    marker = Path(item["marker"])
    if item["x"] == 1 and not marker.exists():
        marker.write_text("died")
        os._exit(1)  # the worker process dies, as when a node is lost
    return {"x": item["x"] * 2}


def test_ray_retries_a_task_whose_worker_died(ray_cluster):
    from visreward.study.backends import RayBackend

    events = []
    be = RayBackend(num_cpus=1, max_retries=2)
    marker = str(ray_cluster["home"] / "marker")
    items = [{"x": i, "marker": marker} for i in range(3)]
    be.run(dies_once, items, lambda kind, item, payload: events.append((kind, item["x"],
                                                                        payload)))
    done = sorted((x, p["x"]) for k, x, p in events if k == "done")
    assert done == [(0, 0), (1, 2), (2, 4)]
    assert Path(marker).exists()  # the worker really died once
    assert not [e for e in events if e[0] == "failed"]


def test_the_guides_study_runs_on_the_cluster(ray_cluster, tiny_overrides, tmp_path):
    """The guide's study command, its folder under ``tmp_path``, at a tiny budget on SB3 (so
    that the runs pay no JAX compile), two rewards: a visual run and an oracle one."""
    study = ray_cluster["commands"]["study"].replace("/shared/", f"{tmp_path}/")
    extra = [*tiny_overrides, "--override", "engine=sb3",
             "--override", "rewards=[dense, visual-dense]"]
    out = sh(f"{study} {' '.join(shlex.quote(w) for w in extra)}", ray_cluster["env"], timeout=900)
    folder = tmp_path / "quick"
    assert (folder / "report.md").exists(), out
    results = list((folder / "runs").glob("**/result.json"))
    assert len(results) == 2, out
