"""Demonstrations in the learner (visreward.agents.demo_buffer, .bc): real Pendulum demos,
real SB3 and SBX models, a real tiny classifier."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

from visreward.agents import RunSpec
from visreward.agents.algos import build_model, hyperparams
from visreward.agents.checkpoints import checkpoints
from visreward.agents.demo_buffer import DemoReplayBuffer, demo_transitions
from visreward.agents.inputs import prepare_learner_demos
from visreward.agents.spec import load_classifier, make_vec_env
from visreward.agents.train import train_run
from visreward.classifiers import SuccessClassifier
from visreward.cli import main
from visreward.demos.collect import collect
from visreward.demos.dataset import load_dataset, save_dataset
from visreward.errors import ConfigError
from visreward.tasks import get_task

from ..refine.test_refine import demo_clf  # noqa: F401  (the shared fixture)
from .test_agents import TINY

SBX = pytest.importorskip("sbx", reason="the sbx engine is installed by scripts/setup.sh")


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    """2 expert + 1 random Pendulum episodes, saved."""
    ds = collect(get_task("pendulum"), 2, seed=0, random_episodes=1, progress=False)
    return str(save_dataset(ds, tmp_path_factory.mktemp("demos") / "pendulum.h5"))


def test_the_reset_observation_is_recorded_and_read_back(demos):
    """Each episode stores the observation its reset gave; a transition's observation is
    the state before its step: the reset's for step 0, the previous step's after."""
    ds = load_dataset(demos)
    env = get_task("pendulum").make_env(render=False)
    for e in ds.episodes:
        obs, _ = env.reset(seed=e.seed)
        np.testing.assert_allclose(e.reset_state, gym.spaces.flatten(env.observation_space, obs))
    env.close()
    tr = demo_transitions(ds, ["expert"])
    assert len(tr) == 200 and tr.dropped_first == 0 and tr.episodes == 2
    first = ds.episodes[0]
    np.testing.assert_allclose(tr.obs[0], first.reset_state, rtol=1e-6)
    np.testing.assert_allclose(tr.obs[1:100], first.states[:99], rtol=1e-6)
    np.testing.assert_allclose(tr.next_obs[:100], first.states, rtol=1e-6)
    np.testing.assert_array_equal(tr.frames[:100], first.frames)


def test_a_file_without_reset_observations_loses_each_first_step(demos):
    import dataclasses

    ds = load_dataset(demos)
    old = dataclasses.replace(ds, episodes=tuple(dataclasses.replace(e, reset_state=None)
                                                 for e in ds.episodes))
    tr = demo_transitions(old, ["expert"])
    assert len(tr) == 198 and tr.dropped_first == 2
    np.testing.assert_allclose(tr.obs[0], ds.episodes[0].states[0], rtol=1e-6)


def _model(engine, demos, ratio, batch=32):
    spec = RunSpec(task="pendulum", algo="sac", reward="sparse", seed=0, steps=100,
                   overrides={**TINY["sac"], "batch_size": batch, "learning_starts": 10_000},
                   engine=engine, demo_ratio=ratio, demos=demos)
    params = hyperparams("sac", "pendulum", spec.overrides)
    model = build_model("sac", make_vec_env(spec, 1, None), params, 0, engine=engine,
                        extra={"replay_buffer_class": DemoReplayBuffer,
                               "replay_buffer_kwargs": {"demo_ratio": ratio}})
    ld = prepare_learner_demos(spec)
    marked = type(ld.transitions)(**{**ld.transitions.__dict__,
                                     "obs": ld.transitions.obs + 1000.0})
    model.replay_buffer.batch_size = model.batch_size
    model.replay_buffer.set_demos(marked, ld.rewards)
    model.learn(60)  # fills the online buffer; no update before learning_starts
    return model


@pytest.mark.parametrize("engine", ["sb3", "sbx"])
def test_every_gradient_steps_batch_holds_the_share_of_demonstrations(demos, engine):
    """SB3 samples a batch per gradient step, SBX all of a train call's batches at once:
    either way each batch of 32 rows starts with round(0.25 * 32) = 8 demonstration rows
    (marked by observations shifted by 1000) followed by 24 online ones."""
    model = _model(engine, demos, 0.25)
    rb, seen = model.replay_buffer, []
    sample = rb.sample

    def recording(n, env=None):
        out = sample(n, env=env)
        seen.append(out.observations.numpy())
        return out

    rb.sample = recording
    model.train(gradient_steps=3, batch_size=32)
    assert [len(s) for s in seen] == ([32] * 3 if engine == "sb3" else [96])
    batches = np.concatenate(seen).reshape(3, 32, -1)
    is_demo = batches[:, :, 0] > 500
    assert is_demo[:, :8].all() and not is_demo[:, 8:].any()


def test_oracle_demo_rewards_come_from_the_recorded_measures(demos):
    spec = RunSpec(task="pendulum", algo="sac", reward="sparse", seed=0, steps=100,
                   demo_ratio=0.5, demos=demos, overrides={"reward_scale": 3})
    ld = prepare_learner_demos(spec)
    task = get_task("pendulum")
    want = [3 * task.sparse_reward(m) for m in ld.transitions.measures]
    np.testing.assert_allclose(ld.rewards, want)
    assert set(np.unique(ld.rewards)) <= {0.0, -3.0}


def _final_buffer(run):
    with open(checkpoints(run / "checkpoints")[0].buffer, "rb") as f:
        return pickle.load(f)


def test_visual_demo_rewards_are_the_classifiers_and_follow_its_refinement(tmp_path, demo_clf):  # noqa: F811
    """A visual run's demonstration rewards are 2P - 1 of its classifier on their frames;
    after a vice run's refinement rounds they are the final version's on the same frames."""
    _, clf_path = demo_clf
    kw = dict(task="pendulum", algo="sac", reward="visual-dense", seed=0, steps=400,
              classifier=clf_path, overrides=TINY["sac"], eval_every=200, eval_episodes=1,
              checkpoint_every=200, demo_ratio=0.5)
    first = RunSpec(**kw)
    ld = prepare_learner_demos(first, load_classifier(first))
    p = SuccessClassifier.load(clf_path).predict(ld.transitions.frames)
    np.testing.assert_allclose(ld.rewards, 2 * p - 1, atol=1e-5)

    run = tmp_path / "vice"
    train_run(RunSpec(**kw, refine="vice", refine_every=200), run)
    rb = _final_buffer(run)
    assert isinstance(rb, DemoReplayBuffer) and rb.demo_size == len(ld.transitions)
    final = SuccessClassifier.load(run / "classifier.pt").predict(ld.transitions.frames)
    np.testing.assert_allclose(rb.demo_rewards, 2 * final - 1, atol=2e-2)  # float16 store
    assert np.abs(rb.demo_rewards - ld.rewards).max() > 1e-3


@pytest.mark.parametrize("engine", ["sb3", "sbx"])
def test_a_resumed_run_keeps_its_demonstration_buffer(tmp_path, demos, engine):
    kw = dict(task="pendulum", algo="sac", reward="dense", seed=0, overrides=TINY["sac"],
              eval_every=100, eval_episodes=1, checkpoint_every=100, engine=engine,
              demo_ratio=0.5, demos=demos)
    run = tmp_path / "run"
    train_run(RunSpec(**kw, steps=200), run)
    before = _final_buffer(run)
    res = train_run(RunSpec(**kw, steps=300), run, resume=True)
    assert res["resumed_from"] == 200 and res["steps"] == 300
    after = _final_buffer(run)
    assert after.demo_size == before.demo_size == 200
    np.testing.assert_array_equal(after.demo_obs, before.demo_obs)
    np.testing.assert_array_equal(after.demo_rewards, before.demo_rewards)
    assert after.size() == 300


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_the_bc_term_pulls_the_actor_onto_the_demonstration_actions(demos, algo):
    """BCSAC / BCTD3 (SBX) with a large bc_weight: after 300 updates the actor's
    deterministic actions on the demonstration states are much nearer the demonstrated
    ones."""
    from visreward.agents.bc import BCSAC, BCTD3

    model, err = _bc_model(algo, demos, bc_weight=50.0)
    assert isinstance(model, {"sac": BCSAC, "td3": BCTD3}[algo]) and model.bc_weight == 50.0
    before = err()
    model.train(gradient_steps=300, batch_size=32)
    assert err() < 0.3 * before


def test_bc_pretraining_of_a_td3_actor(demos):
    """clone_actor on SBX's TD3, whose actor is deterministic."""
    from visreward.agents.bc import clone_actor

    model, err = _bc_model("td3", demos)
    before = err()
    stats = clone_actor(model, 300, seed=0)
    assert err() < 0.3 * before and stats["last_loss"] < stats["first_loss"]


def _bc_model(algo, demos, **keys):
    """An SBX model of ``algo`` on Pendulum with the demonstrations and 60 steps of online
    data, and its error: the mean squared distance of its deterministic actions on the
    demonstration states from the demonstrated ones."""
    spec = RunSpec(task="pendulum", algo=algo, reward="sparse", seed=0, steps=100,
                   engine="sbx", demo_ratio=0.5, demos=demos,
                   overrides={**TINY[algo], "learning_starts": 10_000, **keys})
    params = hyperparams(algo, "pendulum", spec.overrides)
    model = build_model(algo, make_vec_env(spec, 1, None), params, 0, engine="sbx",
                        extra={"replay_buffer_class": DemoReplayBuffer,
                               "replay_buffer_kwargs": {"demo_ratio": 0.5}})
    ld = prepare_learner_demos(spec)
    model.replay_buffer.batch_size = model.batch_size
    model.replay_buffer.set_demos(ld.transitions, ld.rewards)
    model.learn(60)
    target = model.replay_buffer.demo_actions

    def err():
        act, _ = model.predict(ld.transitions.obs, deterministic=True)
        return float(((model.policy.scale_action(act) - target) ** 2).mean())

    return model, err


def test_bc_pretraining_clones_the_actor_before_rl(tmp_path, demos):
    """bc_pretrain_steps 300 and no RL update (learning_starts past the run): the trained
    actor's deterministic actions on the demonstration states are much nearer the
    demonstrated ones than the same seed's untrained actor's; a resume does not clone again."""
    import json

    over = {**TINY["sac"], "learning_starts": 10_000}
    kw = dict(task="pendulum", algo="sac", reward="sparse", seed=0, engine="sbx",
              demo_ratio=0.5, demos=demos, eval_every=100, eval_episodes=1,
              checkpoint_every=100)
    run = tmp_path / "run"
    train_run(RunSpec(**kw, steps=100, overrides={**over, "bc_pretrain_steps": 300}), run)
    clone = json.loads((run / "bc_pretrain.json").read_text())
    assert clone["steps"] == 300 and clone["last_loss"] < 0.5 * clone["first_loss"]
    train = json.loads((run / "train.json").read_text())
    assert train["wall_s"] >= clone["wall_s"] > 0  # the cloning counts in the wall time
    ld = prepare_learner_demos(RunSpec(**kw, steps=100, overrides=over))
    fresh = _model("sbx", demos, 0.5)
    cloned = SBX.SAC.load(run / "model.zip", device="cpu")

    def err(model):
        act, _ = model.predict(ld.transitions.obs, deterministic=True)
        return float(((model.policy.scale_action(act) - fresh.replay_buffer.demo_actions) ** 2
                      ).mean())

    assert err(cloned) < 0.3 * err(fresh)
    mtime = (run / "bc_pretrain.json").stat().st_mtime_ns
    train_run(RunSpec(**kw, steps=200, overrides={**over, "bc_pretrain_steps": 300}), run,
              resume=True)
    assert (run / "bc_pretrain.json").stat().st_mtime_ns == mtime


@pytest.mark.parametrize("args, message", [
    (["--algo", "ppo", "--demo-ratio", "0.5"], "demo_ratio is for off-policy algorithms"),
    (["--algo", "sac", "--demo-ratio", "1"], "demo_ratio must be a number in [0, 1)"),
    (["--algo", "sac", "--demo-ratio", "-0.1"], "demo_ratio must be a number in [0, 1)"),
    (["--algo", "sac", "--demo-ratio", "0.5", "--task", "reacher"], "holds task 'pendulum'"),
    (["--algo", "sac", "--demo-ratio", "0.5", "--demo-kinds", "expert,bogus"],
     "demo_kinds ['bogus'] are not episode kinds"),
    (["--algo", "sac", "--engine", "sbx", "bc_weight=1"], "needs demo_ratio > 0"),
    (["--algo", "sac", "--demo-ratio", "0.5", "bc_weight=1"],
     "implemented for sac and td3 on engine 'sbx'"),
    (["--algo", "ddpg", "--demo-ratio", "0.5", "--engine", "sbx", "bc_weight=1"],
     "implemented for sac and td3 on engine 'sbx'"),
    (["--algo", "sac", "--demo-ratio", "0.5", "bc_pretrain_steps=10"],
     "implemented for sac and td3 on engine 'sbx'"),
    (["--algo", "sac", "--engine", "sbx", "bc_pretrain_steps=-1"],
     "bc_pretrain_steps must be an integer >= 0, got -1"),
    (["--algo", "sac", "intervene_episodes=5"], "needs demo_ratio > 0"),
    (["--algo", "sac", "--demo-ratio", "0.5", "intervene_episodes=5", "intervene_share=2"],
     "intervene_share must be a number in (0, 1], got 2"),
    (["--algo", "ppo", "intervene_episodes=5"], "off-policy run, not ppo's"),
])
def test_bad_demonstration_options_get_one_clear_error_before_any_work(
        tmp_path, capsys, demos, args, message):
    out = tmp_path / "run"
    given = ["--demos", demos] if "--demo-ratio" in args else []
    argv = ["train", "--task", "pendulum", "--reward", "dense", "--steps", "100",
            *given, "--out", str(out), "--quiet", *args]
    if argv.count("--task") == 2:
        i = argv.index("--task")
        del argv[i:i + 2]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_demo_ratio_is_in_the_run_identity_only_when_set():
    base = dict(task="pendulum", algo="sac", reward="dense", seed=0, steps=100)
    assert "demo_ratio" not in RunSpec(**base).identity()
    s = RunSpec(**base, demo_ratio=0.5)
    assert s.identity()["demo_ratio"] == 0.5
    assert s.slug == "pendulum/sac/dense+demos0.5/seed0"
    with pytest.raises(ConfigError, match="demo_kinds"):
        RunSpec(**base, demo_kinds=["expert"])


def test_demonstration_runs_read_the_packaged_demonstration_entries():
    """``<task>+demos@<engine>`` applies to demonstration runs on that engine only; a task
    variant (fetch-reach-goal) reads the entries of the task it varies."""
    plain = hyperparams("sac", "fetch-reach-goal")
    on_sbx = RunSpec(task="fetch-reach-goal", algo="sac", reward="dense", seed=0, steps=10,
                     engine="sbx", demo_ratio=0.5).hyperparams()
    on_sb3 = RunSpec(task="fetch-reach-goal", algo="sac", reward="dense", seed=0, steps=10,
                     demo_ratio=0.5).hyperparams()
    assert on_sb3 == plain and "bc_weight" not in plain
    assert on_sbx["bc_weight"] > 0 and on_sbx["policy_kwargs"]["layer_norm"] is True
    assert on_sbx["bc_pretrain_steps"] == 2000 and on_sbx["learning_starts"] == 0
    entry = ("bc_weight", "bc_pretrain_steps", "learning_starts", "policy_kwargs")
    assert {k: v for k, v in on_sbx.items() if k not in entry} == {
        k: v for k, v in plain.items() if k not in entry}
