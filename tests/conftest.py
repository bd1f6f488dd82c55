"""Shared test set-up: headless rendering, and the session's one Ray cluster (started with
the commands of docs/guide.md's "Running on a Ray cluster", as a user would)."""

import contextlib
import io
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
# The guide's cluster runs with Ray's token authentication off, on every node and for every
# driver (docs/guide.md, "Running on a Ray cluster"); Ray reads this when it is imported.
os.environ.setdefault("RAY_AUTH_MODE", "disabled")

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "guide.md"


def cluster_commands() -> dict[str, str]:
    """The guide's cluster commands by role: ``head``, ``node``, ``study``, ``stop``."""
    section = GUIDE.read_text().split("## Running on a Ray cluster", 1)[1].split("\n## ", 1)[0]
    match = re.search(r"^```console\n(.*?)^```", section, re.M | re.S)
    assert match, "the guide's Ray section has no console block"
    lines = [ln.strip() for ln in re.sub(r"\\\n\s*", " ", match.group(1)).splitlines()]
    commands = [ln for ln in lines if ln and not ln.startswith("#")]
    roles = {"head": "ray start --head", "node": "ray start --address",
             "study": "study run", "stop": "ray stop"}
    found = {role: [c for c in commands if key in c] for role, key in roles.items()}
    assert all(len(v) == 1 for v in found.values()), found
    return {role: v[0] for role, v in found.items()}


def pytest_configure(config: pytest.Config) -> None:
    """Under ``pytest -n N`` with N no more than the cores, each xdist worker runs on a core
    of its own: what it starts (study and tuning workers, their PyTorch threads) sizes itself
    to that core (``visreward.study.backends.usable_cores``) instead of every test worker
    spinning threads for all the cores."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "0"))
    if not worker.startswith("gw") or not hasattr(os, "sched_setaffinity"):
        return
    cores = sorted(os.sched_getaffinity(0))
    if 1 < count <= len(cores):
        os.sched_setaffinity(0, {cores[int(worker[2:]) % len(cores)]})


@pytest.fixture
def all_cores():
    """Every core of the machine for this test's process (a pinned xdist worker's too), and
    its own cores back after."""
    if not hasattr(os, "sched_setaffinity"):
        pytest.skip("no CPU affinity on this platform")
    mine = os.sched_getaffinity(0)
    os.sched_setaffinity(0, range(os.cpu_count() or 1))
    try:
        yield sorted(os.sched_getaffinity(0))
    finally:
        os.sched_setaffinity(0, mine)


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist reads the groups
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under ``pytest -n`` (scripts/test.sh): the tests that share the one Ray cluster run in
    one worker, as do the README replay's commands, which build on each other in order."""
    for item in items:
        if "ray_cluster" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("ray"))


@contextlib.contextmanager
def _put_back(cwd: Path | None) -> Iterator[tuple[io.StringIO, io.StringIO]]:
    """Run the block from ``cwd`` with stdout and stderr captured (the two buffers it
    yields), then put back the environment, the working folder, ``sys.argv``, ``sys.path``
    and torch's thread count."""
    import torch

    env, threads, here = dict(os.environ), torch.get_num_threads(), Path.cwd()
    argv, path = list(sys.argv), list(sys.path)
    out, err = io.StringIO(), io.StringIO()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            yield out, err
    finally:
        os.chdir(here)
        os.environ.clear()
        os.environ.update(env)
        sys.argv[:], sys.path[:] = argv, path
        torch.set_num_threads(threads)


def _exit_code(call: Callable[[], int | None]) -> int:
    """``call()``'s return value, or the code of the ``SystemExit`` it raises (argparse's
    errors, a script's ``raise SystemExit(main())``): 0 for None, 2 for a message."""
    try:
        code = call()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) or exc.code is None else 2
    return 0 if code is None else code


def cli_in_process(args: list[str], cwd: Path | None = None) -> tuple[int, str, str]:
    """``visreward ARGS`` through :func:`visreward.cli.main` in this process (from ``cwd``):
    ``(exit code, stdout, stderr)``, with the environment, the working folder and torch's
    thread count put back afterwards. A subprocess would prove nothing more where the test
    is of what the command does, and each would pay the imports again (~3 s)."""
    from visreward.cli import main

    with _put_back(cwd) as (out, err):
        code = _exit_code(lambda: main(args))
    return code, out.getvalue(), err.getvalue()


def script_in_process(script: Path, args: list[str]) -> tuple[int, str, str]:
    """``python SCRIPT ARGS`` in this process (``runpy``, as ``__main__``, its folder first
    on ``sys.path`` as Python puts it): ``(exit code, stdout, stderr)``, with what
    :func:`cli_in_process` puts back put back. For the experiment and benchmark scripts,
    whose tests are of what they print; each subprocess would pay the imports again."""
    import runpy

    with _put_back(None) as (out, err):
        sys.argv[:] = [str(script), *args]
        sys.path.insert(0, str(script.parent))

        def run() -> None:
            runpy.run_path(str(script), run_name="__main__")

        code = _exit_code(run)
    return code, out.getvalue(), err.getvalue()


def sh(command: str, env: dict[str, str], timeout: float = 300) -> str:
    out = subprocess.run(command, shell=True, cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=timeout)
    assert out.returncode == 0, f"{command}\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out.stdout + out.stderr


@pytest.fixture(scope="session")
def ray_cluster():
    """A head and a second node on this machine, as the guide starts them (one cluster per
    test session; the tests connect to it in-process and through the CLI)."""
    ray = pytest.importorskip("ray", reason="the ray extra is installed by scripts/setup.sh")
    home = tempfile.mkdtemp(prefix="vr-ray-", dir="/tmp")  # Ray's token and settings
    env = {**os.environ, "HOME": home}
    cmds = cluster_commands()
    sh(cmds["head"], env)
    try:
        sh(cmds["node"].replace("HEAD", "127.0.0.1"), env)
        old_home = os.environ.get("HOME")
        os.environ["HOME"] = home
        try:
            ray.init(address="auto", log_to_driver=False)
            address = ray.get_runtime_context().gcs_address
            yield {"env": env, "commands": cmds, "home": Path(home), "address": address}
            ray.shutdown()
        finally:
            if old_home is None:
                os.environ.pop("HOME", None)
            else:
                os.environ["HOME"] = old_home
    finally:
        sh(cmds["stop"], env)


