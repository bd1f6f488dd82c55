import os
import subprocess
import sys
from pathlib import Path

import pytest

TINY_OVERRIDES = [
    "engine=sb3",  # tiny runs on SB3: no JAX import or compile per run (quick.yaml says sbx)
    "steps={pendulum: 200}", "eval_episodes=2", "curve_every=100", "curve_episodes=1",
    "checkpoint_every=100", "demos_train=2", "demos_test=2", "classifiers=[fast]",
    "reward_classifiers=[fast]", "classifier_train={epochs: 1, progress_bar: false}",
    # a 2000-row buffer: every checkpoint pickles the whole buffer (SB3's default is 1e6 rows)
    "overrides={sac: {learning_starts: 50, batch_size: 32, buffer_size: 2000, "
    "policy_kwargs: {net_arch: [16]}}}",
]


def cli(*args: str, timeout: float = 600, **kw) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run([sys.executable, "-m", "visreward.cli", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, **kw)


@pytest.fixture
def tiny_overrides() -> list[str]:
    out = []
    for o in TINY_OVERRIDES:
        out += ["--override", o]
    return out


def mtimes(root: Path) -> dict[str, float]:
    return {str(p.relative_to(root)): p.stat().st_mtime_ns
            for p in sorted((root / "runs").glob("**/result.json"))}
