"""Demonstrations in the learner (visreward.agents.demo_buffer, .bc): real Pendulum demos,
real SB3 and SBX models, a real tiny classifier."""

import importlib.util
import pickle
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from visreward.agents import RunSpec
from visreward.agents.algos import build_model, hyperparams, model_class
from visreward.agents.checkpoints import checkpoints, load_buffer
from visreward.agents.demo_buffer import (
    DemoReplayBuffer,
    DemoTransitions,
    attach_demos,
    check_demo_batch,
    demo_transitions,
)
from visreward.agents.inputs import prepare_learner_demos
from visreward.agents.spec import load_classifier, load_run, make_vec_env
from visreward.agents.train import train_run
from visreward.classifiers import SuccessClassifier
from visreward.cli import main
from visreward.demos.collect import collect
from visreward.demos.dataset import load_dataset, save_dataset
from visreward.errors import ConfigError
from visreward.tasks import get_task

from ..refine.test_refine import demo_clf  # noqa: F401  (the shared fixture)
from .test_agents import TINY

needs_sbx = pytest.mark.skipif(importlib.util.find_spec("sbx") is None,
                               reason="the sbx engine is installed by scripts/setup.sh")
"""For the SBX tests only: the SB3 ones run without it."""
ENGINES = ["sb3", pytest.param("sbx", marks=needs_sbx)]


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
    np.testing.assert_array_equal(tr.actions[:100], first.actions)
    np.testing.assert_array_equal(tr.actions[100:], ds.episodes[1].actions)
    np.testing.assert_array_equal(tr.frames[:100], first.frames)


def test_a_file_without_reset_observations_loses_each_first_step(demos):
    import dataclasses

    ds = load_dataset(demos)
    old = dataclasses.replace(ds, episodes=tuple(dataclasses.replace(e, reset_state=None)
                                                 for e in ds.episodes))
    tr = demo_transitions(old, ["expert"])
    assert len(tr) == 198 and tr.dropped_first == 2
    np.testing.assert_allclose(tr.obs[0], ds.episodes[0].states[0], rtol=1e-6)
    np.testing.assert_array_equal(tr.actions[:99], ds.episodes[0].actions[1:])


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


@pytest.mark.parametrize("engine", ENGINES)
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


def _small_buffer(ratio=0.25, batch=8, demos=10, size=64, n_envs=1, ends=None, **nstep):
    """A DemoReplayBuffer on a 3-d observation box and Pendulum's action box [-2, 2], with
    ``demos`` recorded rows whose observations start at 1000 + i and whose rewards are 10 + i
    (so a sampled row names the stored row it came from); ``ends``: the rows that end an
    episode, ``nstep``: ``n_steps`` and ``gamma``."""
    rb = DemoReplayBuffer(size, gym.spaces.Box(-np.inf, np.inf, (3,), np.float32),
                          gym.spaces.Box(-2.0, 2.0, (1,), np.float32), device="cpu",
                          n_envs=n_envs, demo_ratio=ratio, batch_size=batch, **nstep)
    i = np.arange(demos, dtype=np.float32)
    rb.set_demos(DemoTransitions(obs=np.stack([1000 + i, i, i], 1),
                                 actions=(i % 5 - 2)[:, None] * 0.9,
                                 next_obs=np.stack([2000 + i, i, i], 1),
                                 frames=np.zeros((demos, 2, 2, 3), np.uint8), measures=None,
                                 episodes=1, dropped_first=0,
                                 ends=None if ends is None else np.isin(np.arange(demos), ends)),
                 10 + i)
    return rb


def _add(rb, k, reward, done=0.0, intervention=None):
    """One online step of every env (observations k), ``intervention``: {env: action}."""
    n = rb.n_envs
    infos = [{} if i not in (intervention or {}) else {"intervention": intervention[i]}
             for i in range(n)]
    rb.add(np.full((n, 3), k, np.float32), np.full((n, 3), k + 0.5, np.float32),
           np.zeros((n, 1), np.float32), np.full(n, reward, np.float32), np.full(n, done),
           infos)


def test_a_sampled_batchs_demonstration_rows_carry_what_was_stored():
    """Each demonstration row of a batch is one stored row whole: its reward, action and
    next observation, and done 0 (a time-out bootstraps), beside online rows that ended
    their episode (done 1) with reward -5."""
    rb = _small_buffer()
    for k in range(20):
        _add(rb, k, reward=-5.0, done=1.0)
    out = rb.sample(64)  # 8 batches of 2 demonstration rows and 6 online ones
    obs, rew, done = out.observations.numpy(), out.rewards.numpy()[:, 0], out.dones.numpy()[:, 0]
    is_demo = (obs[:, 0] >= 1000).reshape(8, 8)
    assert is_demo[:, :2].all() and not is_demo[:, 2:].any()
    demo = is_demo.reshape(-1)
    row = (obs[demo, 0] - 1000).astype(int)
    np.testing.assert_array_equal(rew[demo], rb.demo_rewards[row])
    np.testing.assert_array_equal(rew[demo], 10 + row)
    np.testing.assert_array_equal(out.actions.numpy()[demo], rb.demo_actions[row])
    np.testing.assert_array_equal(out.next_observations.numpy()[demo, 0], 2000 + row)
    assert (done[demo] == 0).all() and (done[~demo] == 1).all() and (rew[~demo] == -5).all()


def test_n_step_rows_sum_their_episodes_rewards_up_to_its_end():
    """With n_steps 3 and gamma 0.5, a demonstration row of the episodes 0-3 and 4-9 sums
    the rewards 10 + j of its next rows within its episode, bootstraps from the last one's
    next state with 0.5 ** (rows summed), and never crosses into the next episode; online
    rows are SB3's n-step ones (reward -1, episodes of 10 steps): the same sum of -1s and
    discount. With n_steps 1 (the default) samples carry no discounts, as SB3's."""
    rb = _small_buffer(ends=[3, 9], n_steps=3, gamma=0.5)
    for k in range(30):
        _add(rb, k, reward=-1.0, done=float(k % 10 == 9))
    out = rb.sample(800)
    obs, rew = out.observations.numpy()[:, 0], out.rewards.numpy()[:, 0]
    disc, nxt = out.discounts.numpy()[:, 0], out.next_observations.numpy()[:, 0]
    demo = obs >= 1000
    expect = {0: (2, 10 + 11 / 2 + 12 / 4), 1: (3, 11 + 12 / 2 + 13 / 4), 2: (3, 12 + 13 / 2),
              3: (3, 13), 7: (9, 17 + 18 / 2 + 19 / 4), 8: (9, 18 + 19 / 2), 9: (9, 19)}
    for row, (last, ret) in expect.items():
        at = demo & (obs == 1000 + row)
        assert at.any()
        np.testing.assert_allclose(rew[at], ret, rtol=1e-6)
        np.testing.assert_array_equal(nxt[at], 2000 + last)
    steps = np.round(np.log(disc) / np.log(0.5)).astype(int)
    np.testing.assert_allclose(rew[demo], [_chain(r, s) for r, s in
                                           zip(obs[demo] - 1000, steps[demo], strict=True)])
    np.testing.assert_allclose(rew[~demo], -(1 - 0.5**steps[~demo]) / 0.5, rtol=1e-6)
    assert set(steps[~demo]) == {1, 2, 3} and set(steps[demo]) == {1, 2, 3}
    one_step = _small_buffer()
    _add(one_step, 0, reward=-1.0)
    assert one_step.sample(8).discounts is None


def _chain(row, steps):
    """The return of ``steps`` demonstration rows from ``row`` (rewards 10 + j, gamma 0.5)."""
    return sum(0.5**j * (10 + row + j) for j in range(int(steps)))


@pytest.mark.parametrize("ratio, batch, message", [
    (0.001, 256, r"demo_ratio 0.001 at batch size 256 gives round\(0.256\) = 0 "
                 r"demonstration rows.*at least 1/256 = 0.00390625"),
    (0.999, 256, r"demo_ratio 0.999 at batch size 256 gives 256 demonstration rows of 256, "
                 r"no online row.*at most 255/256 = 0.99609375"),
    (0.5, 1, r"demo_ratio 0.5 at batch size 1: a batch of 1 cannot hold both"),
])
def test_a_ratio_that_leaves_a_side_of_the_batch_empty_is_refused(ratio, batch, message):
    """With bc_weight > 0 a batch without demonstration rows makes the BC term the mean of
    none (NaN); a batch without online rows learns from the demonstrations only."""
    with pytest.raises(ConfigError, match=message):
        check_demo_batch(ratio, batch)


@pytest.mark.parametrize("ratio, batch", [(0.0, 256), (1 / 256, 256), (255 / 256, 256),
                                          (0.5, 2), (0.25, 32)])
def test_ratios_that_give_both_sides_rows_pass(ratio, batch):
    check_demo_batch(ratio, batch)


def test_the_buffer_refuses_a_mix_with_an_empty_side():
    """The second line of defence: attach_demos and sample refuse such a ratio too."""
    rb = _small_buffer(ratio=0.01, batch=8)
    _add(rb, 0, reward=0.0)
    with pytest.raises(ConfigError, match=r"demo_ratio 0\.01 at batch size 8"):
        rb.sample(8)
    tr = DemoTransitions(obs=rb.demo_obs, actions=np.zeros((10, 1), np.float32),
                         next_obs=rb.demo_next_obs, frames=np.zeros((10, 2, 2, 3), np.uint8),
                         measures=None, episodes=1, dropped_first=0)
    model = SimpleNamespace(replay_buffer=_small_buffer(ratio=0.999), batch_size=256)
    with pytest.raises(ConfigError, match=r"demo_ratio 0\.999 at batch size 256"):
        attach_demos(model, tr, np.zeros(10, np.float32))


def test_intervention_rows_are_rescored_with_their_online_copies():
    """Rows an intervener took over (env 1 at steps 1 and 4 of a 4-slot ring) sit in the
    demonstrations and in the online buffer; after a relabelling of the online buffer,
    set_demo_rewards gives them their online copies' new rewards. The step-1 row's slot was
    overwritten at step 5: it keeps the reward it had."""
    rb = _small_buffer(size=8, n_envs=2)  # 8 rows: 4 slots of 2 envs
    for k in range(6):
        _add(rb, k, reward=-1.0 - k, intervention={1: np.array([1.0])} if k in (1, 4) else None)
    assert rb.demo_size == 12
    np.testing.assert_array_equal(rb.demo_obs[10:, 0], [1, 4])
    rb.rewards[:] = np.arange(8, dtype=np.float32).reshape(4, 2)  # the refinement's relabel
    rb.set_demo_rewards(np.full(10, 7.0, np.float32))
    np.testing.assert_array_equal(rb.demo_rewards[:10], 7.0)
    assert rb.demo_rewards[11] == rb.rewards[0, 1] == 1.0  # step 4 is in slot 0
    assert rb.demo_rewards[10] == -2.0  # step 1's slot holds step 5 now
    restored = pickle.loads(pickle.dumps(rb))  # a checkpoint's buffer: the same after resume
    restored.rewards[0, 1] = 42.0
    restored.set_demo_rewards(np.full(10, 7.0, np.float32))
    assert restored.demo_rewards[11] == 42.0
    for key in ("demo_slots", "adds"):  # a buffer pickled before rows kept their slots
        del restored.__dict__[key]
    old = pickle.loads(pickle.dumps(restored))
    old.rewards[0, 1] = -9.0
    old.set_demo_rewards(np.full(10, 7.0, np.float32))
    np.testing.assert_array_equal(old.demo_rewards[10:], [-2.0, 42.0])  # kept as they were


def test_oracle_demo_rewards_come_from_the_recorded_measures(demos):
    spec = RunSpec(task="pendulum", algo="sac", reward="sparse", seed=0, steps=100,
                   demo_ratio=0.5, demos=demos, overrides={"reward_scale": 3})
    ld = prepare_learner_demos(spec)
    task = get_task("pendulum")
    want = [3 * task.sparse_reward(m) for m in ld.transitions.measures]
    np.testing.assert_allclose(ld.rewards, want)
    assert set(np.unique(ld.rewards)) <= {0.0, -3.0}


def test_visual_sparse_demo_rewards_are_the_classifiers_decision_times_the_scale(
        tmp_path, demo_clf):  # noqa: F811
    """visual-sparse: 0 where P >= the classifier's threshold, else -1, times reward_scale.
    The tiny classifier's P lies in a narrow band: its threshold is moved into the band's
    widest gap, so that both decisions occur and no P is near the cut."""
    demos, clf_path = demo_clf
    clf = SuccessClassifier.load(clf_path)
    tr = demo_transitions(load_dataset(demos))
    p = clf.predict(tr.frames)
    u = np.unique(p)
    gap = int(np.argmax(np.diff(u)))
    assert u[gap + 1] - u[gap] > 1e-4  # the classifier's two paths agree to ~1e-6
    clf.metadata["threshold"] = float((u[gap] + u[gap + 1]) / 2)
    clf.save(tmp_path / "pendulum-tiny.pt")
    spec = RunSpec(task="pendulum", algo="sac", reward="visual-sparse", seed=0, steps=100,
                   classifier=str(tmp_path / "pendulum-tiny.pt"), demo_ratio=0.5,
                   overrides={"reward_scale": 2})
    ld = prepare_learner_demos(spec, load_classifier(spec))
    np.testing.assert_array_equal(ld.transitions.frames, tr.frames)
    np.testing.assert_array_equal(ld.rewards, 2 * np.where(p >= clf.threshold, 0.0, -1.0))
    assert set(np.unique(ld.rewards)) == {0.0, -2.0}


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


@pytest.mark.parametrize("engine", ENGINES)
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


@needs_sbx
def test_a_demonstration_run_learns_from_n_step_returns(tmp_path, demos):
    """SB3 ignores n_steps when it is given a buffer class; a demonstration run hands it to
    its DemoReplayBuffer, whose batches then carry the n-step discounts (a BC run's update
    reads them)."""
    run = tmp_path / "run"
    over = {**TINY["sac"], "n_steps": 3, "bc_weight": 1.0, "gamma": 0.9}
    train_run(RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, overrides=over,
                      steps=100, eval_every=100, eval_episodes=1, checkpoint_every=100,
                      engine="sbx", demo_ratio=0.5, demos=demos), run)
    _, model = load_run(run)
    load_buffer(model, checkpoints(run / "checkpoints")[0].buffer)  # as a resume loads it
    rb = model.replay_buffer
    assert (rb.n_steps, rb.gamma) == (3, 0.9)
    steps = np.log(rb.sample(256).discounts.numpy()) / np.log(0.9)  # gamma ** rows summed
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-4)
    summed = np.round(steps).astype(int).ravel()
    assert set(summed) <= {1, 2, 3} and (summed == 3).mean() > 0.9


@needs_sbx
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


@needs_sbx
@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_the_bc_settings_change_the_actor_update_as_documented(demos, algo):
    """The same update (state, batch, noise) under each setting: with bc_weight 0 the actor
    moves as under the engine's own SAC / TD3, its loss the same; bc_weight 50 adds the BC
    term to the loss and moves the actor elsewhere; the Q-filter (which drops the
    demonstration rows the critic rates below the actor's own actions) shrinks the term;
    bc_decay_steps 1000 makes weight 50 at step 500 the update of weight 25, and at step
    1000 and after the update of weight 0; bc_on_mean clones SAC's mean action, not its
    sample: a smaller term (no spread in it) and another actor, and TD3's update unchanged.
    The critic's update is the same under all."""
    import jax
    import sbx

    model, _ = _bc_model(algo, demos, bc_weight=50.0)
    steps = model.policy_delay  # the last of them updates the actor
    n_actor = len(jax.tree_util.tree_leaves(model.policy.actor_state.params))

    def update(train):
        """(actor loss, actor and critic parameters) after ``train``; the model restored."""
        keep = (model.policy.actor_state, model.policy.qf_state,
                getattr(model, "ent_coef_state", None), model.key, model._n_updates)
        np.random.seed(0)  # the same batch
        train()
        params = [np.asarray(x) for x in jax.tree_util.tree_leaves(
            (model.policy.actor_state.params, model.policy.qf_state.params))]
        loss = model.logger.name_to_value["train/actor_loss"]
        model.policy.actor_state, model.policy.qf_state, ent, model.key, model._n_updates = keep
        if ent is not None:
            model.ent_coef_state = ent
        return loss, params[:n_actor], params[n_actor:]

    def with_bc(weight, qfilter=False, decay=0, at=None, on_mean=False):
        def train():
            model.bc_weight, model.bc_qfilter, model.bc_decay_steps = weight, qfilter, decay
            model.bc_on_mean = on_mean
            model.num_timesteps = now if at is None else at
            model.train(gradient_steps=steps, batch_size=32)
        return update(train)

    def gap(a, b):
        return max(float(np.abs(x - y).max()) for x, y in zip(a, b, strict=True))

    now = model.num_timesteps
    plain = update(lambda: {"sac": sbx.SAC, "td3": sbx.TD3}[algo].train(model, steps, 32))
    zero, bc, filtered = with_bc(0.0), with_bc(50.0), with_bc(50.0, qfilter=True)
    assert zero[0] == pytest.approx(plain[0], rel=1e-6) and gap(zero[1], plain[1]) < 1e-6
    assert bc[0] > plain[0] + 1 and gap(bc[1], plain[1]) > 1e-4
    assert plain[0] < filtered[0] < bc[0] - 0.1
    half, half_decayed = with_bc(25.0), with_bc(50.0, decay=1000, at=500)
    assert half_decayed[0] == pytest.approx(half[0], rel=1e-6)
    assert gap(half_decayed[1], half[1]) < 1e-6
    for at in (1000, 5000):
        done = with_bc(50.0, decay=1000, at=at)
        assert done[0] == pytest.approx(plain[0], rel=1e-6) and gap(done[1], plain[1]) < 1e-6
    mean = with_bc(50.0, on_mean=True)
    if algo == "sac":
        assert plain[0] < mean[0] < bc[0] and gap(mean[1], bc[1]) > 1e-6
    else:
        assert mean[0] == pytest.approx(bc[0], rel=1e-6) and gap(mean[1], bc[1]) < 1e-6
    for _, _, critic in (zero, bc, filtered, half_decayed, mean):
        assert gap(critic, plain[2]) < 1e-6


@needs_sbx
def test_subset_min_takes_the_minimum_of_a_drawn_subset_of_critics():
    """REDQ's target: the minimum over 2 of 4 critics, drawn by the key; over all 4 (or
    subset 0) SBX's minimum."""
    import jax
    import jax.numpy as jnp

    from visreward.agents.bc import subset_min

    q = jnp.array([[[1.0]], [[2.0]], [[3.0]], [[4.0]]])  # 4 critics, 1 row
    assert float(subset_min(q, jax.random.PRNGKey(0), 0)[0, 0]) == 1.0
    assert float(subset_min(q, jax.random.PRNGKey(0), 4)[0, 0]) == 1.0
    drawn = {float(subset_min(q, jax.random.PRNGKey(k), 2)[0, 0]) for k in range(40)}
    assert drawn <= {1.0, 2.0, 3.0} and len(drawn) > 1  # never 4: no pair has 4 as its min


@needs_sbx
def test_critic_subset_makes_the_critic_redqs(tmp_path, demos):
    """critic_subset 4 of 4 critics draws the whole ensemble, so its critic update is SBX's
    (to float tolerance); 2 of 4 gives another critic. With it the actor's Q is the critics' mean,
    so the actor's loss differs from the minimum's under the same critic. A run with it and
    no BC term trains BCSAC, with no BC term (no NaN)."""
    import jax
    import sbx

    from visreward.agents.bc import BCSAC

    kw = {"policy_kwargs": {"net_arch": [32, 32], "n_critics": 4}}
    model, _ = _bc_model("sac", demos, bc_weight=1.0, critic_subset=4, **kw)
    assert isinstance(model, BCSAC) and model.critic_subset == 4
    np.random.seed(0)
    d = model.replay_buffer.sample(32)
    args = (model.policy.actor_state, model.policy.qf_state, model.ent_coef_state,
            d.observations.numpy(), d.actions.numpy(), d.next_observations.numpy(),
            d.rewards.numpy().ravel(), d.dones.numpy().ravel(),
            np.full(32, model.gamma, np.float32), jax.random.PRNGKey(3))

    def critic(state):
        return [np.asarray(x) for x in jax.tree_util.tree_leaves(state.params)]

    sbx_qf, (sbx_loss, _), _ = sbx.SAC.update_critic(*args)
    all_qf, (all_loss, _), _ = BCSAC.update_critic_subset(*args, 4)
    _, (two_loss, _), _ = BCSAC.update_critic_subset(*args, 2)
    assert float(all_loss) == pytest.approx(float(sbx_loss), rel=1e-6)
    assert all(np.allclose(a, b, atol=1e-7) for a, b in zip(critic(all_qf), critic(sbx_qf),
                                                           strict=True))
    assert float(two_loss) != pytest.approx(float(sbx_loss), rel=1e-4)

    obs, act = d.observations.numpy(), d.actions.numpy()
    losses = [float(BCSAC.update_actor_bc(model.policy.actor_state, model.policy.qf_state,
                                          model.ent_coef_state, obs, act,
                                          jax.random.PRNGKey(5), 16, 1.0, False, False,
                                          mean)[2]) for mean in (False, True)]
    assert losses[0] > losses[1]  # -min Q above -mean Q

    run = tmp_path / "run"  # no demonstrations, no BC term: REDQ's critic alone
    train_run(RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=100,
                      overrides={**TINY["sac"], "learning_starts": 50, "critic_subset": 2,
                                 **kw}, eval_every=100, eval_episodes=1,
                      checkpoint_every=100, engine="sbx"), run)
    assert model_class("sac", "sbx", {"critic_subset": 2}) is BCSAC
    _, plain = load_run(run)  # as the engine's SAC, which evaluates the same policy
    assert plain.critic_subset == 2  # saved with the model
    act, _ = plain.predict(np.zeros((1, 3), np.float32), deterministic=True)
    assert np.isfinite(act).all()


@pytest.mark.parametrize("over, message", [
    ({"critic_subset": 1}, r"critic_subset=1 must be between 2 and policy_kwargs' n_critics"),
    ({"critic_subset": 3}, r"critic_subset=3 must be between 2 .*n_critics \(2\)"),
    ({"critic_subset": 2.5}, r"critic_subset must be an integer >= 0, got 2\.5"),
])
def test_a_bad_critic_subset_is_refused(over, message):
    from visreward.agents.algos import check_hyperparams

    with pytest.raises(ConfigError, match=message):
        check_hyperparams("sac", {**TINY["sac"], **over}, "sbx")
    with pytest.raises(ConfigError, match=r"critic_subset=2 is implemented for sac on "
                                          r"engine 'sbx', not td3"):
        check_hyperparams("td3", {"critic_subset": 2}, "sbx")


@needs_sbx
def test_the_q_filter_clones_only_the_demonstration_actions_the_critic_prefers():
    """_bc_term on 3 demonstration rows and 1 online row, with a critic that rates an
    action by its closeness to the observation: the Q-filter keeps rows 0 and 2, where the
    demonstrated action is the closer one; the scale is the batch's mean |Q(s, pi)|."""
    import jax.numpy as jnp

    from visreward.agents.bc import _bc_term

    def q_min(obs, act):
        return -((act - obs) ** 2).sum(-1, keepdims=True)

    obs = jnp.array([[0.5], [0.5], [-0.5], [0.0]])
    demo = jnp.array([[0.4], [-0.5], [-0.5], [9.0]])  # row 3 is an online row
    pi = jnp.array([[0.0], [0.6], [0.5], [0.0]])
    q_pi = q_min(obs, pi)
    err = np.array([0.16, 1.21, 1.0])  # |pi - demo|^2 of the demonstration rows
    scale = float(jnp.abs(q_pi).mean())  # (0.25 + 0.01 + 1.0 + 0) / 4
    got = {q: float(_bc_term(q_min, obs, demo, pi, q_pi, 3, 2.0, q)) for q in (False, True)}
    assert got[False] == pytest.approx(2.0 * scale * err.mean(), rel=1e-5)
    assert got[True] == pytest.approx(2.0 * scale * (err * [1, 0, 1]).mean(), rel=1e-5)


@needs_sbx
def test_bc_pretraining_of_a_td3_actor(demos):
    """clone_actor on SBX's TD3, whose actor is deterministic."""
    from visreward.agents.bc import clone_actor

    model, err = _bc_model("td3", demos)
    before = err()
    stats = clone_actor(model, 300, seed=0)
    assert err() < 0.3 * before and stats["last_loss"] < stats["first_loss"]


@needs_sbx
def test_critic_pretraining_fits_the_critic_alone_to_the_demonstrations(demos):
    """pretrain_critic: the critic's TD loss on the demonstrations falls, its target
    network follows it, and the actor is left as it was; its targets carry no entropy
    bonus (SBX's critic update reads the coefficient as 0)."""
    import jax

    from visreward.agents.bc import _no_entropy_bonus, pretrain_critic

    zero = _no_entropy_bonus()
    assert float(zero.apply_fn({"params": zero.params})) == 0.0

    model, err = _bc_model("sac", demos)
    before, target = err(), model.policy.qf_state.target_params
    stats = pretrain_critic(model, 300, seed=0)
    assert stats["steps"] == 300 and stats["last_loss"] < 0.7 * stats["first_loss"]
    assert err() == before
    moved = jax.tree_util.tree_map(lambda a, b: float(abs(a - b).max()), target,
                                   model.policy.qf_state.target_params)
    assert max(jax.tree_util.tree_leaves(moved)) > 0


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


@needs_sbx
def test_bc_pretraining_clones_the_actor_before_rl(tmp_path, demos):
    """bc_pretrain_steps 300 and no RL update (learning_starts past the run): the trained
    actor's deterministic actions on the demonstration states are much nearer the
    demonstrated ones than the same seed's untrained actor's; a resume does not clone again."""
    import json

    import sbx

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
    cloned = sbx.SAC.load(run / "model.zip", device="cpu")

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
    pytest.param(["--algo", "sac", "--engine", "sbx", "bc_weight=1"], "needs demo_ratio > 0",
                 marks=needs_sbx),
    (["--algo", "sac", "--demo-ratio", "0.5", "bc_weight=1"],
     "implemented for sac and td3 on engine 'sbx'"),
    pytest.param(["--algo", "ddpg", "--demo-ratio", "0.5", "--engine", "sbx", "bc_weight=1"],
                 "implemented for sac and td3 on engine 'sbx'", marks=needs_sbx),
    (["--algo", "sac", "--demo-ratio", "0.5", "bc_pretrain_steps=10"],
     "implemented for sac and td3 on engine 'sbx'"),
    pytest.param(["--algo", "sac", "--engine", "sbx", "bc_pretrain_steps=-1"],
                 "bc_pretrain_steps must be an integer >= 0, got -1", marks=needs_sbx),
    pytest.param(["--algo", "td3", "--demo-ratio", "0.5", "--engine", "sbx",
                  "critic_pretrain_steps=10"],
                 "critic_pretrain_steps=10 is implemented for sac on engine 'sbx', not td3",
                 marks=needs_sbx),
    pytest.param(["--algo", "sac", "--engine", "sbx", "critic_pretrain_steps=10"],
                 "critic_pretrain_steps: acts on the demonstration buffer", marks=needs_sbx),
    (["--algo", "sac", "intervene_episodes=5"], "needs demo_ratio > 0"),
    (["--algo", "sac", "--demo-ratio", "0.5", "intervene_episodes=5", "intervene_share=2"],
     "intervene_share must be a number in (0, 1], got 2"),
    (["--algo", "ppo", "intervene_episodes=5"], "off-policy run, not ppo's"),
    (["--algo", "sac", "n_steps=0"], "n_steps must be an integer >= 1, got 0"),
    (["--algo", "sac", "--demo-ratio", "0.5", "intervene_episodes=5", "n_steps=3"],
     "n_steps=3 with intervene_episodes"),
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
    assert on_sbx["batch_size"] == 256 and on_sbx["policy_kwargs"]["net_arch"] == [256, 256]
    entry = ("bc_weight", "bc_pretrain_steps", "learning_starts", "policy_kwargs", "batch_size")
    assert {k: v for k, v in on_sbx.items() if k not in entry} == {
        k: v for k, v in plain.items() if k not in entry}
