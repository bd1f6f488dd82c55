"""Interventions (visreward.agents.interventions): real Pendulum runs in which the scripted
expert, or a stand-in for a person, takes over; their steps join the demonstration buffer."""

import pickle

import numpy as np

from visreward.agents import RunSpec
from visreward.agents.checkpoints import checkpoints
from visreward.agents.train import train_run
from visreward.tasks import get_task

from ..refine.test_refine import demo_clf  # noqa: F401  (the shared fixture)
from .test_agents import TINY
from .test_demo_buffer import demos  # noqa: F401  (the module's fixture)


def _buffer(run):
    with open(checkpoints(run / "checkpoints")[0].buffer, "rb") as f:
        return pickle.load(f)


def _spec(demos, steps, **keys):  # noqa: F811
    return RunSpec(task="pendulum", algo="sac", reward="sparse", seed=0, steps=steps,
                   overrides={**TINY["sac"], **keys}, eval_every=100, eval_episodes=1,
                   checkpoint_every=100, demo_ratio=0.5, demos=demos)


def test_the_scripted_expert_takes_over_and_its_steps_join_the_demonstrations(
        tmp_path, demos):  # noqa: F811
    """intervene_episodes 1, after 30 policy steps: in the first 100-step episode the
    expert acts from step 30 on. Those 70 steps are stored with its actions, in the online
    buffer and appended to the 200 recorded demonstration rows; the second episode and a
    resumed run's third are the policy's own."""
    run = tmp_path / "run"
    spec = _spec(demos, 200, intervene_episodes=1, intervene_after=30)
    assert train_run(spec, run)["intervention_transitions"] == 70
    rb = _buffer(run)
    assert rb.demo_recorded == 200 and rb.demo_size == 270
    np.testing.assert_array_equal(rb.demo_actions[200:], rb.actions[30:100, 0])
    np.testing.assert_array_equal(rb.demo_obs[200:], rb.observations[30:100, 0])
    np.testing.assert_array_equal(rb.demo_next_obs[200:], rb.next_observations[30:100, 0])
    np.testing.assert_array_equal(rb.demo_rewards[200:], rb.rewards[30:100, 0])

    # the expert's own action from the same state: replay the episode in a fresh env
    task = get_task("pendulum")
    env = task.make_env(render=False)
    env.reset(seed=0)
    env.unwrapped.state = np.array([np.arctan2(*rb.observations[30, 0, 1::-1]),
                                    rb.observations[30, 0, 2]])
    expert = task.expert()
    expert.reset(env.unwrapped, np.random.default_rng(0))
    want = expert.act(env.unwrapped, rb.observations[30, 0]) / 2.0  # scaled into [-1, 1]
    np.testing.assert_allclose(rb.demo_actions[200], want, atol=1e-5)

    res = train_run(_spec(demos, 300, intervene_episodes=1, intervene_after=30), run,
                    resume=True)
    assert res["resumed_from"] == 200 and res["intervention_transitions"] == 70
    assert _buffer(run).demo_size == 270


class Joystick:
    """A stand-in for a person: pushes +3 every tenth step, beyond Pendulum's box of +-2
    (so it is clipped to +2, which the policy's [-1, 1] units store as 1)."""

    def begin(self, env, episode):
        self.episodes = getattr(self, "episodes", 0) + 1

    def act(self, env, obs, t):
        return np.array([3.0], np.float32) if t % 10 == 0 else None


def test_a_persons_intervener_is_given_to_the_run(tmp_path, demos):  # noqa: F811
    joystick = Joystick()
    res = train_run(_spec(demos, 200), tmp_path / "run", interveners=[joystick])
    assert res["intervention_transitions"] == 20 and joystick.episodes >= 2
    rb = _buffer(tmp_path / "run")
    np.testing.assert_array_equal(rb.demo_actions[200:], 1.0)
    assert rb.actions[10, 0, 0] == 1.0 and not np.all(rb.actions[1:10, 0, 0] == 1.0)


def test_a_refining_runs_intervention_rows_follow_the_relabelled_rewards(
        tmp_path, demo_clf):  # noqa: F811
    """A vice run's round (at its end) relabels the online buffer from the stored frames'
    embeddings; the expert's steps (30 to 99 of the first episode) are in both stores, and
    after the round their demonstration rows hold their online copies' new rewards, not
    those of the classifier they were collected under."""
    _, clf_path = demo_clf
    run = tmp_path / "run"
    spec = RunSpec(task="pendulum", algo="sac", reward="visual-dense", seed=0, steps=200,
                   classifier=clf_path, overrides={**TINY["sac"], "intervene_episodes": 1,
                                                   "intervene_after": 30},
                   eval_every=200, eval_episodes=1, checkpoint_every=200, demo_ratio=0.5,
                   refine="vice", refine_every=200)
    assert train_run(spec, run)["intervention_transitions"] == 70
    rb = _buffer(run)
    assert rb.demo_recorded == 200 and rb.demo_size == 270
    np.testing.assert_array_equal(rb.demo_rewards[200:], rb.rewards[30:100, 0])
