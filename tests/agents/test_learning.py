"""The learning check (slow: ~8 min on 2 cores): run with `bash scripts/test.sh -m slow`.

Pendulum, SAC, 15k steps: `dense` and `visual-dense` (a T-CNN trained on the paper-default
data: 10 expert demonstrations, no extra negatives) each reach >= 90% success over 100 test
episodes.
"""

import pytest

from visreward.agents import RunSpec
from visreward.agents.evaluate import evaluate_run
from visreward.agents.train import train_run
from visreward.classifiers import train_classifier
from visreward.demos.collect import collect
from visreward.tasks import get_task


@pytest.mark.slow
@pytest.mark.parametrize("reward", ["dense", "visual-dense"])
def test_pendulum_sac_learns(tmp_path, reward):
    clf_path = None
    if reward.startswith("visual"):
        ds = collect(get_task("pendulum"), 10, seed=0, progress=False)
        clf, _ = train_classifier(ds, "tcnn", seed=0, progress_bar=False)
        clf_path = str(clf.save(tmp_path / "pendulum-tcnn.pt"))
    spec = RunSpec(task="pendulum", algo="sac", reward=reward, seed=0, steps=15000,
                   classifier=clf_path, eval_every=5000, eval_episodes=5,
                   checkpoint_every=15000)
    train_run(spec, tmp_path / "run", torch_threads=1)
    ev = evaluate_run(tmp_path / "run", episodes=100, progress=False)
    assert ev["success_rate"] >= 0.9, ev
