"""Demonstration starts (visreward.agents.demo_starts): training episodes replayed to a
demonstration's state, on real Pendulum and Pusher episodes and a real Pendulum run."""

import csv
import dataclasses
import json
import pickle

import numpy as np
import pytest

from visreward.agents import RunSpec
from visreward.agents.checkpoints import checkpoints
from visreward.agents.demo_starts import (
    DemoStarts,
    ReplayMismatch,
    replay,
    start_paths,
    start_settings,
)
from visreward.agents.train import train_run
from visreward.demos.collect import collect
from visreward.demos.dataset import load_dataset
from visreward.errors import ConfigError
from visreward.tasks import get_task

from .test_agents import TINY
from .test_demo_buffer import demos  # noqa: F401  (the module's fixture)


@pytest.fixture(scope="module")
def paths(demos):  # noqa: F811
    return start_paths(load_dataset(demos).episodes)


def test_only_successful_seeded_episodes_give_paths(demos):  # noqa: F811
    eps = load_dataset(demos).episodes
    got = start_paths(eps)
    want = [e.seed for e in eps if e.episode_success]
    assert [p.seed for p in got] == want and "random" not in {e.kind for e in eps
                                                               if e.seed in want}
    assert start_paths([dataclasses.replace(eps[0], seed=-1)]) == ()


def test_a_pusher_demonstration_replays_to_its_recorded_state():
    """The robot task the starts are for: an expert episode recorded with its frames, then
    replayed in a fresh env without rendering, reaches the recorded state at every step
    asked (MuJoCo is deterministic), and a perturbed record is refused."""
    task = get_task("pusher")
    ds = collect(task, 1, seed=1, progress=False)
    (path,) = start_paths(ds.episodes)
    env = task.make_env(render=False)
    for k in (1, 40, 100):
        obs, _ = replay(env, path, k)
        np.testing.assert_array_equal(obs, path.states[k - 1])
    bad = dataclasses.replace(path, states=path.states + 1e-3)
    with pytest.raises(ReplayMismatch, match="seed 1 to step 7"):
        replay(env, bad, 7)
    env.close()


def test_a_start_does_not_move_the_envs_own_random_stream(paths):
    """The task's own starts after a run of demonstration starts are the ones the env
    draws without them."""
    task = get_task("pendulum")
    plain, started = task.make_env(render=False), task.make_env(render=False)
    plain.reset(seed=5)
    wrapped = DemoStarts(started, paths, share=0.5, latest=90, seed=[0, 0, 1])
    wrapped.reset(seed=5)
    for _ in range(12):
        obs, info = wrapped.reset()
        want, _ = plain.reset()
        if info["demo_start"] == 0:
            np.testing.assert_array_equal(obs, want)


def test_starts_are_drawn_per_episode_and_the_learner_acts_the_rest(paths):
    """share 1: every episode starts at a step in [1, latest] of a path, reproducibly from
    the seed, and lasts the episode's remaining steps; share 0: none does."""
    task = get_task("pendulum")

    def draws(share, seed):
        env = DemoStarts(task.make_env(render=False), paths, share, 30, seed)
        ks, lengths = [], []
        for _ in range(6):
            _obs, info = env.reset()
            ks.append(info["demo_start"])
            n, done = 0, False
            while not done:
                _obs, _r, term, trunc, _ = env.step(env.action_space.sample())
                n, done = n + 1, term or trunc
            lengths.append(n)
        return ks, lengths

    ks, lengths = draws(1.0, [0, 0, 1])
    assert all(1 <= k <= 30 for k in ks) and len(set(ks)) > 1
    assert lengths == [task.episode_steps - k for k in ks]
    assert draws(1.0, [0, 0, 1])[0] == ks and draws(1.0, [1, 0, 1])[0] != ks
    assert draws(0.0, [0, 0, 1]) == ([0] * 6, [task.episode_steps] * 6)


def test_a_fading_share_moves_the_starts_to_the_tasks_own(paths):
    """demo_start_fade N: the share falls linearly from its value at episode 0 to 0 at
    episode N and stays there, so the draws after N are all the task's own starts; the
    draws before N are the fixed share's wherever both start from a demonstration."""
    task = get_task("pendulum")
    env = DemoStarts(task.make_env(render=False), paths, 1.0, 30, [0, 0, 1], fade=4)
    assert [env.share_at(e) for e in (0, 1, 2, 4, 9)] == [1.0, 0.75, 0.5, 0.0, 0.0]
    fixed = DemoStarts(task.make_env(render=False), paths, 1.0, 30, [0, 0, 1])
    faded = [env.reset()[1]["demo_start"] for _ in range(8)]
    kept = [fixed.reset()[1]["demo_start"] for _ in range(8)]
    assert faded[0] == kept[0] and faded[4:] == [0] * 4 and all(kept)
    assert all(f in (0, k) for f, k in zip(faded, kept, strict=True))


@pytest.mark.parametrize("keys, match", [
    ({"demo_start_share": 1.5}, r"demo_start_share must be a number in \[0, 1\], got 1.5"),
    ({"demo_start_share": "half"}, "demo_start_share must be a number"),
    ({"demo_start_share": 1, "demo_start_latest": 0},
     r"demo_start_latest must be an integer step in \[1, 99\]"),
    ({"demo_start_share": 1, "demo_start_latest": 100},
     r"task 'pendulum' runs 100 steps\), got 100"),
    ({"demo_start_latest": 40}, "demo_start_share is 0 \\(none\\)"),
    ({"demo_start_fade": 500}, "demo_start_fade places the demonstration starts"),
    ({"demo_start_share": 1, "demo_start_fade": -1},
     "demo_start_fade must be a whole number of episodes >= 0"),
    ({"demo_start_share": 1, "demo_start_fade": 2.5}, "got 2.5"),
])
def test_bad_start_keys_are_refused(keys, match):
    with pytest.raises(ConfigError, match=match):
        start_settings(keys, get_task("pendulum"))


def test_starts_need_the_runs_demonstrations(tmp_path):
    spec = RunSpec(task="pendulum", algo="sac", reward="sparse", seed=0, steps=100,
                   overrides={**TINY["sac"], "demo_start_share": 0.5})
    with pytest.raises(ConfigError, match="demo_start_share: acts on the demonstration"):
        train_run(spec, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_a_run_starts_its_training_episodes_from_the_demonstrations(tmp_path, demos):  # noqa: F811
    """A real run with every training episode started from a demonstration: its monitor
    counts the learner's steps only (episodes shorter than the task's 100), and its
    learning curve's episodes start from the task's own reset (full length)."""
    spec = RunSpec(task="pendulum", algo="sac", reward="sparse", seed=0, steps=300,
                   overrides={**TINY["sac"], "demo_start_share": 1.0, "demo_start_latest": 50},
                   eval_every=300, eval_episodes=1, checkpoint_every=300, demo_ratio=0.5,
                   demos=demos)
    res = train_run(spec, tmp_path / "run")
    assert res["steps"] == 300
    config = json.loads((tmp_path / "run" / "config.json").read_text())
    assert config["hyperparams"]["demo_start_share"] == 1.0
    with open(checkpoints(tmp_path / "run" / "checkpoints")[0].buffer, "rb") as f:
        rb = pickle.load(f)
    ends = np.flatnonzero(rb.timeouts[:300, 0])
    assert len(ends) >= 3 and np.all(np.diff(ends) < 100)  # every episode cut short
    # the curve's training columns count those learner steps: a return per step compares
    # with a run of full episodes, the return alone does not
    last = list(csv.DictReader((tmp_path / "run" / "curve.csv").open()))[-1]
    assert 50 <= float(last["mean_train_length"]) < 100
