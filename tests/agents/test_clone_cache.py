"""The clone cache (visreward.agents.clone_cache): real Pendulum demonstrations, real SBX
runs at tiny budgets. A loaded clone trains, bit for bit, what the run's own cloning would."""

import json

import numpy as np
import pytest

from visreward.agents import RunSpec
from visreward.agents.spec import load_run
from visreward.agents.train import train_run
from visreward.demos.collect import collect
from visreward.demos.dataset import save_dataset
from visreward.study.units import CLONES, execute_run
from visreward.tasks import get_task

from .test_agents import TINY
from .test_demo_buffer import needs_sbx

pytestmark = needs_sbx


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    ds = collect(get_task("pendulum"), 2, seed=0, progress=False)
    return str(save_dataset(ds, tmp_path_factory.mktemp("demos") / "pendulum.h5"))


def _spec(path, **kw):
    base = dict(task="pendulum", algo="sac", reward="sparse", seed=0, steps=100,
                engine="sbx", demo_ratio=0.5, demos=path, eval_every=100, eval_episodes=1,
                checkpoint_every=100,
                overrides={**TINY["sac"], "bc_weight": 1, "bc_pretrain_steps": 50})
    return RunSpec(**{**base, **kw})


def _clone(run):
    return json.loads((run / "bc_pretrain.json").read_text())


def _params(run):
    import jax

    _, model = load_run(run)
    return [np.asarray(x) for x in jax.tree_util.tree_leaves(model.policy.actor_state.params)]


def _study_run(root, spec):
    from visreward.study.work import RunItem

    run = root / "runs" / spec.reward / f"seed{spec.seed}"
    execute_run(RunItem(spec=spec.to_dict(), run_dir=str(run), eval_episodes=1, root=str(root)))
    return run


def test_a_studys_runs_that_clone_alike_share_one_clone_and_train_as_if_they_had_cloned(
        tmp_path, demos):
    root = tmp_path / "study"
    cache = root / CLONES
    first = _clone(_study_run(root, _spec(demos)))
    assert "from_cache" not in first and len(list(cache.glob("*.json"))) == 1
    # another arm of the same seed (its reward) finds the clone; its figures are the clone's
    hit = _clone(b := _study_run(root, _spec(demos, reward="constant")))
    assert hit["from_cache"] == next(cache.glob("*.json")).stem
    assert {k: hit[k] for k in first} == first  # losses and the clone's own wall time
    train_run(_spec(demos, reward="constant"), tmp_path / "c")  # the same run, no cache
    assert "from_cache" not in _clone(tmp_path / "c")
    for loaded, own in zip(_params(b), _params(tmp_path / "c"), strict=True):
        np.testing.assert_array_equal(loaded, own)
    # another seed is another clone
    assert "from_cache" not in _clone(_study_run(root, _spec(demos, seed=1)))
    assert len(list(cache.glob("*.json"))) == len(list(cache.glob("*.msgpack"))) == 2
