"""The control arms of a demonstration run (RunSpec.control, the constant reward), the
curve point at step 0 and the time to skill: real Pendulum demonstrations, real SBX runs at
tiny budgets."""

import csv
import importlib.util
import json

import pytest

from visreward.agents import RunSpec
from visreward.agents.callbacks import CURVE_FIELDS, first_point_at, time_to_skill
from visreward.agents.train import train_run
from visreward.cli import main
from visreward.demos.collect import collect
from visreward.demos.dataset import save_dataset
from visreward.errors import ConfigError
from visreward.tasks import get_task

from .test_agents import TINY

pytestmark = pytest.mark.skipif(importlib.util.find_spec("sbx") is None,
                                reason="the sbx engine is installed by scripts/setup.sh")
CLONE = {**TINY["sac"], "bc_pretrain_steps": 100}


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    """3 expert + 1 random Pendulum episodes, saved."""
    ds = collect(get_task("pendulum"), 3, seed=0, random_episodes=1, progress=False)
    return str(save_dataset(ds, tmp_path_factory.mktemp("demos") / "pendulum.h5"))


def _spec(path, **kw):
    base = dict(task="pendulum", algo="sac", reward="sparse", seed=0, steps=200,
                engine="sbx", demo_ratio=0.5, demos=path, overrides=CLONE, eval_every=100,
                eval_episodes=2, checkpoint_every=100)
    return RunSpec(**{**base, **kw})


def _curve(run):
    with (run / "curve.csv").open() as f:
        return list(csv.DictReader(f))


def test_bc_only_evaluates_the_cloned_actor_with_no_rl_step(tmp_path, demos):
    """From the CLI: no RL step, one curve point at step 0 (the clone's), a model that
    ``visreward evaluate`` scores; its step-0 point is the step-0 point of the full run
    with the same seed and recipe (the same clone)."""
    bc = tmp_path / "bc"
    assert main(["train", "--task", "pendulum", "--algo", "sac", "--engine", "sbx",
                 "--control", "bc-only", "--demo-ratio", "0.5", "--demos", demos,
                 "--eval-episodes", "2", "--out", str(bc), "--quiet",
                 *[f"{k}={json.dumps(v)}" for k, v in CLONE.items()]]) == 0
    train = json.loads((bc / "train.json").read_text())
    assert train["steps"] == 0 and train["slug"] == "pendulum/sac/bc-only+demos0.5/seed0"
    assert [int(r["step"]) for r in _curve(bc)] == [0]
    assert (bc / "bc_pretrain.json").exists()
    assert main(["evaluate", str(bc), "--episodes", "2", "--quiet"]) == 0
    assert json.loads((bc / "eval.json").read_text())["episodes"] == 2
    full = tmp_path / "full"
    train_run(_spec(demos, reward="constant"), full)
    rows = _curve(full)
    assert [int(r["step"]) for r in rows] == [0, 100, 200]
    assert rows[0]["mean_final_measure"] == _curve(bc)[0]["mean_final_measure"]


def test_a_run_without_cloning_has_its_step_0_point_too(tmp_path, demos):
    run = tmp_path / "run"
    train_run(_spec(demos, overrides=TINY["sac"]), run)
    assert [int(r["step"]) for r in _curve(run)] == [0, 100, 200]
    assert not (run / "bc_pretrain.json").exists()


def test_no_demo_batch_keeps_the_levers_and_drops_only_the_demonstration_rows(tmp_path, demos):
    """The ablation: the demonstration entries' critic, clone and learning_starts; no BC
    term (even where the entry has one: Fetch's) and no demonstration row in a batch,
    though the buffer holds the demonstrations (they were cloned)."""
    fetch = RunSpec(task="fetch-reach", algo="sac", reward="sparse", seed=0, steps=10,
                    engine="sbx", demo_ratio=0.5, control="no-demo-batch").hyperparams()
    full = RunSpec(task="fetch-reach", algo="sac", reward="sparse", seed=0, steps=10,
                   engine="sbx", demo_ratio=0.5).hyperparams()
    assert full["bc_weight"] > 0 and "bc_weight" not in fetch
    assert {k: v for k, v in full.items() if k != "bc_weight"} == fetch
    run = tmp_path / "run"
    train_run(_spec(demos, control="no-demo-batch", overrides={**CLONE, "bc_weight": 0}), run)
    import sbx

    model = sbx.SAC.load(run / "model.zip", device="cpu")
    model.load_replay_buffer(run / "checkpoints" / "step-000000200" / "replay_buffer.pkl")
    rb = model.replay_buffer
    assert rb.demo_size > 0 and rb.demo_per_batch == 0
    assert json.loads((run / "train.json").read_text())["slug"].endswith(
        "sparse+demos0.5+no-demo-batch/seed0")
    assert (run / "bc_pretrain.json").exists()


def test_constant_demonstrations_are_rewarded_minus_one_times_the_scale(demos):
    from visreward.agents.inputs import prepare_learner_demos

    ld = prepare_learner_demos(_spec(demos, reward="constant",
                                     overrides={**CLONE, "reward_scale": 3}))
    assert set(ld.rewards.tolist()) == {-3.0}


def test_demo_episodes_takes_the_first_n_episodes_of_the_kinds(demos):
    from visreward.agents.inputs import prepare_learner_demos

    two = prepare_learner_demos(_spec(demos, demo_episodes=2, demo_kinds=["expert"]))
    assert two.transitions.episodes == 2 and two.record()["episodes"] == 2
    assert _spec(demos, demo_episodes=2).slug == "pendulum/sac/sparse+demos0.5x2/seed0"
    with pytest.raises(ConfigError, match="hold only 3 episodes"):
        prepare_learner_demos(_spec(demos, demo_episodes=4, demo_kinds=["expert"]))


@pytest.mark.parametrize("kw, message", [
    (dict(control="bogus"), "control must be one of bc-only, no-demo-batch"),
    (dict(control="bc-only", demo_ratio=0.0, demos=None), "needs demo_ratio > 0"),
    (dict(control="bc-only"), "steps must be 0, got 200"),
    (dict(control="bc-only", steps=0), "give reward 'constant'"),
    (dict(steps=0), "steps must be a positive integer"),
    (dict(demo_episodes=0), "demo_episodes must be an integer >= 1"),
    (dict(demo_episodes=2, demo_ratio=0.0, demos=None), "demo_episodes must be an integer"),
    (dict(control="no-demo-batch", overrides={**CLONE, "bc_weight": 1}), "has no BC term"),
    (dict(control="no-demo-batch", overrides={**CLONE, "bc_decay_steps": 500}),
     "drop the override\\(s\\) bc_decay_steps"),
])
def test_bad_controls_get_one_clear_error(demos, kw, message):
    with pytest.raises(ConfigError, match=message):
        _spec(demos, **kw).hyperparams()


@pytest.mark.parametrize("args, message", [
    (["--control", "bc-only", "--steps", "100"], "steps must be 0, got 100"),
    (["--control", "bc-only", "bc_pretrain_steps=0"], "clones none: set bc_pretrain_steps"),
    (["--control", "no-demo-batch", "--reward", "sparse", "--steps", "100",
      "intervene_episodes=2"], "takes no interventions"),
    (["--reward", "sparse"], "--steps is required"),
    (["--reward", "sparse", "--steps", "100", "--demo-ratio", "0.001"],
     "at batch size 256 gives round(0.256) = 0 demonstration rows"),
    (["--reward", "sparse", "--steps", "100", "bc_weight=0", "bc_qfilter=true"],
     "bc_weight is 0 (no BC term)"),
    (["--reward", "sparse", "--steps", "100", "bc_weight=0", "bc_on_mean=true"],
     "bc_on_mean shapes the BC term, and bc_weight is 0 (no BC term)"),
    (["--reward", "sparse", "--steps", "100", "bc_on_mean=1"],
     "bc_on_mean must be true or false, got 1"),
    (["--reward", "sparse", "--steps", "100", "bc_weight=0", "bc_decay_steps=500"],
     "bc_decay_steps=500 decays the BC term, and bc_weight is 0"),
    (["--reward", "sparse", "--steps", "100", "bc_decay_steps=-1"],
     "bc_decay_steps must be an integer >= 0, got -1"),
    (["--steps", "100"], "--reward is required"),
])
def test_bad_control_runs_are_refused_before_any_file(tmp_path, capsys, demos, args, message):
    out = tmp_path / "run"
    argv = ["train", "--task", "pendulum", "--algo", "sac", "--engine", "sbx",
            "--demo-ratio", "0.5", "--demos", demos, "--out", str(out), "--quiet", *args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def _write_curve(path, rates):
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
        w.writeheader()
        for i, r in enumerate(rates):
            w.writerow({"step": 1000 * i, "success_rate": r, "mean_length": 0,
                        "mean_oracle_dense_return": 0, "mean_train_return": 0,
                        "wall_s": 10.0 * i, "mean_final_measure": 0})


@pytest.mark.parametrize("rates, held, first", [
    ([0.0, 0.9, 0.1, 0.8, 0.8, 1.0], 3000, 1000),  # a lucky point does not set it
    ([0.9, 0.8, 0.0], 0, 0),  # the step-0 point counts
    ([0.0, 0.5, 0.9], None, 2000),  # the last point alone is unconfirmed
    ([0.0, 0.7, 0.79], None, None),
])
def test_time_to_skill_needs_the_next_point_too(tmp_path, rates, held, first):
    p = tmp_path / "curve.csv"
    _write_curve(p, rates)
    got, lucky = time_to_skill(p), first_point_at(p)
    assert (got or {}).get("step") == held and (lucky or {}).get("step") == first
    if held is not None:
        assert got == {"level": 0.8, "step": held, "wall_s": held / 100}
