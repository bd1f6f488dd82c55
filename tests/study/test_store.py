"""The study store keeps finished work: config edits, locks, kill -9, longer budgets."""

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from .conftest import TINY_OVERRIDES, cli


def tiny_config(tmp: Path, name: str = "tiny", **changes) -> Path:
    """A two-run oracle study (pendulum SAC, dense and sparse) at tiny budgets, as YAML."""
    from importlib import resources

    text = resources.files("visreward").joinpath("configs/studies/quick.yaml").read_text()
    cfg = yaml.safe_load(text)
    for o in TINY_OVERRIDES:
        k, _, v = o.partition("=")
        cfg[k] = yaml.safe_load(v)
    cfg.update(name=name, rewards=["dense", "sparse"], workers=1, **changes)
    path = tmp / f"{name}-{len(list(tmp.glob('*.yaml')))}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def snapshot(root: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``root`` with its size and mtime."""
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(root.rglob("*")) if p.is_file()}


def results(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root / "runs")): p.stat().st_mtime_ns
            for p in sorted((root / "runs").glob("**/result.json"))}


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> tuple[Path, Path]:
    """A finished tiny study (config path, folder), made once for this module."""
    tmp = tmp_path_factory.mktemp("finished")
    cfg = tiny_config(tmp)
    out = tmp / "s"
    r = cli("study", "run", str(cfg), "--out", str(out))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert len(results(out)) == 2
    return cfg, out


@pytest.fixture
def study(finished, tmp_path) -> Path:
    out = tmp_path / "s"
    shutil.copytree(finished[1], out)
    return out


def test_config_edits_keep_every_finished_run(study, tmp_path):
    before = results(study)
    # how often runs are saved does not change a result: nothing is redone
    cfg = tiny_config(tmp_path, checkpoint_every=50)
    files = snapshot(study)
    dry = cli("study", "run", str(cfg), "--out", str(study), "--dry-run")
    assert dry.returncode == 0, dry.stderr
    assert dry.stdout.count(": keep (finished") == 2 and "runs: 2 done" in dry.stdout
    assert snapshot(study) == files  # a dry run changes nothing
    r = cli("study", "run", str(cfg), "--out", str(study))
    assert r.returncode == 0, r.stderr[-3000:]
    assert results(study) == before and "agents:" not in r.stdout

    # a hyperparameter edit makes both runs stale: the dry run says so and changes nothing;
    # the run keeps the old runs aside, whole, and redoes them
    over = {"sac": {"learning_starts": 60, "batch_size": 32, "buffer_size": 2000,
                    "policy_kwargs": {"net_arch": [16]}}}
    cfg = tiny_config(tmp_path, overrides=over)
    files = snapshot(study)
    dry = cli("study", "run", str(cfg), "--out", str(study), "--dry-run")
    assert dry.stdout.count(": redo (made for another config") == 2, dry.stdout
    assert snapshot(study) == files
    old = {k: json.loads((study / "runs" / k).read_text()) for k in before}
    r = cli("study", "run", str(cfg), "--out", str(study))
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.count("kept aside in") == 2
    (aside,) = (study / "superseded").iterdir()
    for k, res in old.items():
        assert json.loads((aside / "runs" / k).read_text()) == res  # kept, byte for byte
        assert (aside / "runs" / k).parent.joinpath("model.zip").exists()
        new = json.loads((study / "runs" / k).read_text())
        assert new["digest"] != res["digest"]
    st = cli("study", "status", str(study))
    assert "2 done" in st.stdout, st.stdout


def test_raising_steps_continues_a_finished_run(study, tmp_path):
    before = {k: json.loads((study / "runs" / k).read_text()) for k in results(study)}
    cfg = tiny_config(tmp_path, steps={"pendulum": 300})
    dry = cli("study", "run", str(cfg), "--out", str(study), "--dry-run")
    assert dry.stdout.count(": continue (finished at fewer steps") == 2, dry.stdout
    r = cli("study", "run", str(cfg), "--out", str(study))
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.count("continuing it") == 2
    for k, old in before.items():
        new = json.loads((study / "runs" / k).read_text())
        assert new["train"]["resumed_from"] == old["train"]["steps"] == 200
        assert new["train"]["steps"] == 300
        (aside,) = (study / "superseded").iterdir()
        assert json.loads((aside / "runs" / k).read_text()) == old


def test_backend_error_changes_nothing(study, tmp_path):
    """A backend that cannot start fails before any file of the study changes."""
    cfg = tiny_config(tmp_path, checkpoint_every=50, backend="ray")
    files = snapshot(study)
    r = subprocess.run([sys.executable, "-c", (
        "import sys, builtins\n"
        "real = builtins.__import__\n"
        "def imp(name, *a, **k):\n"
        "    if name == 'ray' or name.startswith('ray.'):\n"
        "        raise ImportError('no ray here')\n"
        "    return real(name, *a, **k)\n"
        "builtins.__import__ = imp\n"
        "from visreward.cli import main\n"
        f"sys.exit(main(['study', 'run', {str(cfg)!r}, '--out', {str(study)!r}]))\n")],
        capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "needs Ray" in r.stderr, r.stderr[-2000:]
    assert snapshot(study) == files


def _wait(cond, what: str, timeout: float = 300, proc=None) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        if cond():
            return
        if proc is not None:
            assert proc.poll() is None, f"the study ended before: {what}"
        time.sleep(0.2)
    pytest.fail(f"timed out waiting for {what}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (dead, not yet reaped) counts as dead
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return True


def test_lock_refusal_and_kill_minus_9(tmp_path):
    """A second `study run` on a folder is refused naming the first; `kill -9` of the
    driver stops its workers; the rerun finishes and redoes no finished run."""
    cfg = tiny_config(tmp_path, steps={"pendulum": 800})
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "-m", "visreward.cli", "study", "run", str(cfg),
                             "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    runs = out / "runs" / "pendulum" / "sac"
    worker = None
    try:
        def ready() -> bool:  # one run finished, the other checkpointed and training
            done = list(runs.glob("*/seed0/result.json"))
            ckpts = [p for p in runs.glob("*/seed0/checkpoints/step-*/state.json")
                     if not (p.parents[2] / "result.json").exists()]
            return bool(done and ckpts)

        _wait(ready, "a finished run and a checkpoint", proc=proc)
        locks = [p for p in runs.glob("*/seed0/.lock") if p.read_text()]
        (worker,) = {json.loads(p.read_text())["pid"] for p in locks}
        assert worker != proc.pid and _alive(worker)
        os.kill(worker, signal.SIGSTOP)  # the study cannot end while the second one asks
        second = cli("study", "run", str(cfg), "--out", str(out))
        assert second.returncode == 2
        assert f"in use by process {proc.pid} " in second.stderr, second.stderr
        os.kill(proc.pid, signal.SIGKILL)  # the driver alone, not its process group
        proc.wait()
        with contextlib.suppress(ProcessLookupError):
            os.kill(worker, signal.SIGCONT)
        _wait(lambda: not _alive(worker), "the worker to die with its driver", timeout=20)
    finally:
        if worker is not None and _alive(worker):
            os.kill(worker, signal.SIGKILL)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    before = results(out)
    assert len(before) == 1
    r = cli("study", "run", str(cfg), "--out", str(out))  # the dead holder's locks are taken
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    after = results(out)
    assert len(after) == 2 and all(after[k] == v for k, v in before.items())
    resumed = [json.loads(p.read_text())["train"]["resumed_from"]
               for p in runs.glob("*/seed0/result.json")]
    assert max(resumed) > 0  # the interrupted run continued from its checkpoint
    for p in out.rglob("*"):
        assert ".tmp" not in p.name, f"half-written file left: {p}"


def test_a_damaged_result_resumes_instead_of_crashing(study, tmp_path):
    cfg = tiny_config(tmp_path)
    (res,) = list(study.glob("runs/pendulum/sac/dense/seed0/result.json"))
    res.write_bytes(b"")  # what a power loss can leave without fsync
    st = cli("study", "status", str(study))
    assert st.returncode == 0 and "1 done" in st.stdout and "started" in st.stdout, st.stdout
    # the started run's line says how far it got, from its progress.json
    assert "pendulum/sac/dense/seed0: step 200 of 200 (100%)" in st.stdout, st.stdout
    assert "about 0.0 min left" in st.stdout  # what that progress says it has left: nothing
    assert cli("study", "report", str(study)).returncode == 0
    r = cli("study", "run", str(cfg), "--out", str(study))
    assert r.returncode == 0, r.stderr[-3000:]
    assert json.loads(res.read_text())["slug"] == "pendulum/sac/dense/seed0"
    assert list(res.parent.glob("result.json.damaged-*"))  # kept for a look
