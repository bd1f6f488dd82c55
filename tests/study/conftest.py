import subprocess
from pathlib import Path

import pytest

from tests.conftest import cli_in_process

TINY_OVERRIDES = [
    "engine=sb3",  # tiny runs on SB3: no JAX import or compile per run (quick.yaml says sbx)
    "steps={pendulum: 200}", "eval_episodes=2", "curve_every=100", "curve_episodes=1",
    "checkpoint_every=100", "demos_train=2", "demos_test=2", "classifiers=[fast]",
    "reward_classifiers=[fast]", "classifier_train={epochs: 1, progress_bar: false}",
    # a 2000-row buffer: every checkpoint pickles the whole buffer (SB3's default is 1e6 rows)
    "overrides={sac: {learning_starts: 50, batch_size: 32, buffer_size: 2000, "
    "policy_kwargs: {net_arch: [16]}}}",
]


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    """``visreward ARGS`` in this process (:func:`tests.conftest.cli_in_process`), as a
    finished process's record. A test of what a subprocess alone shows (a kill, a lock held
    by another process, imports) starts its own."""
    code, out, err = cli_in_process(list(args))
    return subprocess.CompletedProcess(["visreward", *args], code, out, err)


@pytest.fixture
def tiny_overrides() -> list[str]:
    out = []
    for o in TINY_OVERRIDES:
        out += ["--override", o]
    return out


def mtimes(root: Path) -> dict[str, float]:
    return {str(p.relative_to(root)): p.stat().st_mtime_ns
            for p in sorted((root / "runs").glob("**/result.json"))}
