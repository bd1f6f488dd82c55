import os
import tempfile
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="the ray extra is installed by scripts/setup.sh")


def dies_once(item):
    marker = Path(item["marker"])
    if item["x"] == 1 and not marker.exists():
        marker.write_text("died")
        os._exit(1)  # the worker process dies, as when a node is lost
    return {"x": item["x"] * 2}


@pytest.fixture(scope="module")
def local_ray():
    tmp = tempfile.mkdtemp(prefix="vr-ray-", dir="/tmp")  # short: Ray's socket paths
    old_home = os.environ.get("HOME")
    os.environ["HOME"] = tmp  # Ray's auth token and settings stay in the test's folder
    ray.init(num_cpus=2, _temp_dir=tmp, include_dashboard=False, log_to_driver=False,
             _node_ip_address="127.0.0.1")
    yield tmp
    ray.shutdown()
    if old_home is not None:
        os.environ["HOME"] = old_home


def test_ray_retries_a_task_whose_worker_died(local_ray):
    from visreward.study.backends import RayBackend

    events = []
    be = RayBackend(num_cpus=1, max_retries=2)
    marker = str(Path(local_ray) / "marker")
    items = [{"x": i, "marker": marker} for i in range(3)]
    be.run(dies_once, items, lambda kind, item, payload: events.append((kind, item["x"],
                                                                        payload)))
    done = sorted((x, p["x"]) for k, x, p in events if k == "done")
    assert done == [(0, 0), (1, 2), (2, 4)]
    assert Path(marker).exists()  # the worker really died once
    assert not [e for e in events if e[0] == "failed"]


def test_study_on_ray_backend(local_ray, tmp_path):
    import yaml

    from visreward.study import load_config, run_study

    from .conftest import TINY_OVERRIDES

    ov = {k: yaml.safe_load(v) for k, _, v in (o.partition("=") for o in TINY_OVERRIDES)}
    ov["rewards"] = ["dense", "visual-dense"]
    cfg = load_config("quick", ov)
    report = run_study(cfg, tmp_path / "s", backend="ray")
    assert report.exists()
    assert len(list((tmp_path / "s" / "runs").glob("**/result.json"))) == 2
