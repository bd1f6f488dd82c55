"""Plugins: a task the package does not ship (``examples/my_tasks.py``) reaches every command
and every worker, local and Ray, with no edit of the package. All through the CLI, in
subprocesses, at tiny budgets."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = "examples/my_tasks.py"
STUDY = "examples/my_study.yaml"
TASK = "mountain-car"
TINY = [
    f"steps={{{TASK}: 200}}", "eval_episodes=2", "curve_every=100", "curve_episodes=1",
    "checkpoint_every=100", "demos_train=2", "demos_test=2", "demos_random=0",
    "classifier_train={epochs: 1, progress_bar: false}",
    "overrides={sac: {learning_starts: 50, batch_size: 32, buffer_size: 2000, "
    "policy_kwargs: {net_arch: [16]}}}",
]
TINY_SAC = ["learning_starts=50", "batch_size=32", "policy_kwargs={net_arch: [16]}"]


def visreward(*args: str, env: dict[str, str] | None = None,
              timeout: float = 600) -> subprocess.CompletedProcess[str]:
    """``visreward ARGS`` from the repository root, without the caller's VISREWARD_PLUGINS."""
    base = {k: v for k, v in os.environ.items() if k not in ("VISREWARD_PLUGINS", "PYTHONPATH")}
    return subprocess.run(
        [sys.executable, "-m", "visreward.cli", *args], cwd=ROOT, capture_output=True,
        text=True, timeout=timeout, env={**base, "PYTHONUNBUFFERED": "1", **(env or {})},
    )


def ok(r: subprocess.CompletedProcess[str]) -> str:
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return r.stdout


def overrides() -> list[str]:
    return [w for o in TINY for w in ("--override", o)]


def plugin_names(record: dict) -> list[str]:
    return [p["plugin"] for p in record["plugins"] if TASK in p["registered"].get("task", [])]


# -- loading ------------------------------------------------------------------------------
def test_loading_is_idempotent_and_records_what_a_plugin_registered(tmp_path, monkeypatch):
    from visreward import plugins

    monkeypatch.setattr(plugins, "_LOADED", {})
    monkeypatch.setattr(plugins, "_DISCOVERED", True)  # no entry points, no environment
    monkeypatch.setattr(sys, "path", list(sys.path))
    folder = tmp_path / "lib"
    folder.mkdir()
    (folder / "counting_plugin.py").write_text(
        "from pathlib import Path\n"
        "from visreward.registry import Registry\n"
        "THINGS = Registry('thing')\n"
        "THINGS.register('one', 1)\n"
        "log = Path(__file__).with_suffix('.log')\n"
        "log.write_text(log.read_text() + 'x' if log.exists() else 'x')\n"
    )
    try:
        path = str(folder / "counting_plugin.py")
        assert plugins.load_plugins([path]) == [path]
        assert plugins.load_plugins([path, "counting_plugin"], search_path=[str(folder)]) == [
            path, "counting_plugin"]
        assert (folder / "counting_plugin.log").read_text() == "x"  # imported once
        first, alias = plugins.plugin_records()
        assert first["registered"] == {"thing": ["one"]} and alias["registered"] == {}
        assert first["file"] == path and first["source"] == "--plugin"
        assert plugins.for_workers() == {"plugins": [path, "counting_plugin"],
                                         "plugin_path": [str(folder)]}
    finally:
        sys.modules.pop("counting_plugin", None)


# -- errors -------------------------------------------------------------------------------
def test_a_plugin_that_cannot_be_imported_is_one_error_naming_it(tmp_path):
    r = visreward("--plugin", "no_such_plugin_mod", "tasks")
    assert r.returncode == 2
    assert "plugin 'no_such_plugin_mod'" in r.stderr and "No module named" in r.stderr
    assert "Traceback" not in r.stderr
    broken = tmp_path / "broken_tasks.py"
    broken.write_text("import not_an_installed_dependency\n")
    r = visreward("--plugin", str(broken), "tasks")
    assert r.returncode == 2 and str(broken) in r.stderr
    assert "not_an_installed_dependency" in r.stderr and "Traceback" not in r.stderr
    r = visreward("tasks", env={"VISREWARD_PLUGINS": "no_such_env_plugin"})
    assert r.returncode == 2 and "'no_such_env_plugin' (named by VISREWARD_PLUGINS)" in r.stderr
    cfg = tmp_path / "s.yaml"
    cfg.write_text((ROOT / STUDY).read_text().replace("[my_tasks]", "[no_such_study_plugin]"))
    r = visreward("study", "run", str(cfg), "--out", str(tmp_path / "s"))
    assert r.returncode == 2 and "plugin 'no_such_study_plugin'" in r.stderr
    assert not (tmp_path / "s").exists()  # before any work


def test_plugins_from_the_environment_and_from_entry_points(tmp_path):
    """``VISREWARD_PLUGINS`` (a path here) and an installed package's ``visreward.plugins``
    entry point (a module:function) are loaded by every command."""
    (tmp_path / "ep_tasks.py").write_text(
        "import dataclasses\n"
        "from visreward.tasks import get_task, register_task\n"
        "def register():\n"
        "    register_task(dataclasses.replace(get_task('pendulum'), name='ep-pendulum'))\n"
    )
    dist = tmp_path / "ep_tasks-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: ep-tasks\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[visreward.plugins]\nep = ep_tasks:register\n")
    out = ok(visreward("tasks", env={"PYTHONPATH": str(tmp_path), "VISREWARD_PLUGINS": PLUGIN}))
    assert "ep-pendulum" in out and TASK in out
    out = ok(visreward("tasks"))
    assert "ep-pendulum" not in out and TASK not in out


# -- the example, command by command ---------------------------------------------------------
def test_example_task_through_every_command(tmp_path):
    p = ["--plugin", PLUGIN]
    train, test = tmp_path / "train.h5", tmp_path / "test.h5"
    out = ok(visreward(*p, "demos", "collect", "--task", TASK, "--episodes", "2",
                       "--out", str(train)))
    assert "expert episode success 2/2" in out
    ok(visreward(*p, "demos", "collect", "--task", TASK, "--episodes", "2", "--seed",
                 "1000000", "--out", str(test)))
    info = json.loads(ok(visreward(*p, "demos", "info", str(train))))
    assert info["image_shape"] == [160, 160, 3] and info["task"]["render_fit"] == "resize"
    assert plugin_names(info["created_by"]) == [str(ROOT / PLUGIN)]
    clf = tmp_path / "fast.pt"
    ok(visreward(*p, "classifier", "train", "--task", TASK, "--arch", "fast", "--train",
                 str(train), "--test", str(test), "--out", str(clf), "epochs=1",
                 "progress_bar=false"))
    # two envs in SubprocVecEnv processes: the file plugin's functions travel by value
    run = tmp_path / "run"
    ok(visreward(*p, "train", "--task", TASK, "--algo", "sac", "--reward", "visual-dense",
                 "--classifier", str(clf), "--steps", "200", "--out", str(run),
                 "--eval-every", "100", "--eval-episodes", "1", "--checkpoint-every", "100",
                 "--n-envs", "2", "--quiet", *TINY_SAC, "vec_env=subproc"))
    cfg = json.loads((run / "config.json").read_text())
    assert plugin_names(cfg) == [str(ROOT / PLUGIN)]
    r = visreward("train", "--task", TASK, "--algo", "sac", "--reward", "dense",
                  "--steps", "200", "--out", str(tmp_path / "r2"))
    assert r.returncode == 2 and f"unknown task {TASK!r}" in r.stderr


# -- the example study, on both backends ----------------------------------------------------
@pytest.fixture(scope="module")
def local_study(tmp_path_factory):
    """The example study (``plugins: [my_tasks]``, found on ``PYTHONPATH``) on the local
    backend with 2 workers."""
    out = tmp_path_factory.mktemp("study") / "local"
    r = visreward("study", "run", STUDY, "--out", str(out), "--workers", "2", *overrides(),
                  env={"PYTHONPATH": "examples"})
    return out, r


def test_example_study_on_two_local_workers(local_study):
    out, r = local_study
    ok(r)
    results = sorted((out / "runs").glob("**/result.json"))
    assert len(results) == 2 and (out / "report.md").exists()
    meta = json.loads((out / "study.json").read_text())
    assert meta["config"]["plugins"] == ["my_tasks"] and meta["workers"] == 2
    assert plugin_names(meta) == ["my_tasks"]
    for res in results:  # each worker imported the plugin itself, from its work item
        cfg = json.loads((res.parent / "config.json").read_text())
        assert [p["source"] for p in cfg["plugins"]] == ["work item"]
        assert plugin_names(cfg) == ["my_tasks"]
    status = visreward("study", "status", str(out), env={"PYTHONPATH": "examples"})
    assert "2 done" in ok(status)


@pytest.mark.e2e  # on the session's Ray cluster, which the e2e tier starts
def test_example_study_on_ray(local_study, ray_cluster, tmp_path):
    """The same study on the session's Ray cluster, whose nodes were started without the
    CLI's PYTHONPATH or plugins, as a real cluster's would be; its demos and classifier are
    the local study's (stages whose outputs match are skipped), so only the runs, on Ray
    workers, are new."""
    address, home = ray_cluster["address"], str(ray_cluster["home"])
    out = tmp_path / "ray"
    out.mkdir()
    for stage in ("demos", "classifiers"):
        shutil.copytree(local_study[0] / stage, out / stage)
    r = visreward("study", "run", STUDY, "--out", str(out), "--backend", "ray",
                  "--address", address, *overrides(),
                  env={"PYTHONPATH": "examples", "HOME": home})
    log = ok(r)
    assert "up to date, skipped" in log and "agents: 2 to run" in log
    results = sorted((out / "runs").glob("**/result.json"))
    assert len(results) == 2
    for res in results:
        cfg = json.loads((res.parent / "config.json").read_text())
        assert plugin_names(cfg) == ["my_tasks"]


# -- tuning a plugin task (issue 26's findings) ----------------------------------------------
def test_a_plugin_task_tunes_and_validates(tmp_path):
    """The trials and validation runs run in fresh worker processes, which now import the
    driver's plugins first (they failed with BrokenProcessPool, and the tune exited 0)."""
    out = tmp_path / "tune"
    p = ["--plugin", PLUGIN]
    text = ok(visreward(*p, "tune", "--task", TASK, "--algo", "sac", "--reward", "dense",
                        "--trials", "1", "--steps", "300", "--eval-every", "150",
                        "--out", str(out)))
    assert "trial 0 complete" in text and "\"failed\": 0" in text
    ok(visreward(*p, "tune", "--validate", str(out), "--seeds", "1", "--episodes", "1"))
    summary = json.loads((out / "validation.json").read_text())
    assert [(r["arm"], r["seed"]) for r in summary["runs"]] == [("packaged", 1), ("tuned", 1)]


def test_a_tune_whose_every_trial_failed_exits_non_zero(tmp_path):
    broken = tmp_path / "broken_task.py"
    broken.write_text(
        "from visreward.tasks import Task, register_task\n\n\n"
        "def broken(env):\n    raise RuntimeError('this measure is broken on purpose')\n\n\n"
        "register_task(Task(name='broken-car', env_id='MountainCarContinuous-v0',\n"
        "                   measure=broken, threshold=0.05, camera=None, measure_name='x',\n"
        "                   render_fit='resize'))\n")
    r = visreward("--plugin", str(broken), "tune", "--task", "broken-car", "--algo", "sac",
                  "--reward", "dense", "--trials", "1", "--steps", "200",
                  "--out", str(tmp_path / "tune"))
    assert r.returncode == 2, r.stdout[-2000:] + r.stderr[-2000:]
    assert "every one of the 1 trials run failed" in r.stderr
    assert "broken on purpose" in r.stderr
