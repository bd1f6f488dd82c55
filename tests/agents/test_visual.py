"""Visual rewards with a real (tiny) classifier trained on real Pendulum demonstrations."""


import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3 import SAC

from visreward.agents import RunSpec
from visreward.agents.evaluate import evaluate_run
from visreward.agents.spec import TEST_EPISODE_SEED, env_factory
from visreward.agents.train import train_run
from visreward.classifiers import ArchConfig, SuccessClassifier, train_classifier
from visreward.demos.collect import collect
from visreward.errors import CheckpointError
from visreward.rewards import TaskEnv, VisualReward
from visreward.tasks import get_task

from .test_agents import TINY

TINY_ARCH = ArchConfig(kind="tcnn", widths=(4, 8), pathway_widths=(8,), head_width=8)


@pytest.fixture(scope="module")
def clf_path(tmp_path_factory):
    ds = collect(get_task("pendulum"), 2, seed=0, random_episodes=1, progress=False)
    clf, _ = train_classifier(ds, TINY_ARCH, seed=0, epochs=1, progress_bar=False)
    path = tmp_path_factory.mktemp("clf") / "pendulum-tiny.pt"
    clf.save(path)
    return str(path)


@pytest.mark.parametrize("algo", ["ddpg", "td3", "sac", "ppo"])
@pytest.mark.parametrize("reward", ["visual-dense", "visual-sparse"])
def test_visual_train_and_evaluate(tmp_path, clf_path, algo, reward):
    spec = RunSpec(task="pendulum", algo=algo, reward=reward, seed=0, steps=200,
                   classifier=clf_path, overrides=TINY[algo], eval_every=100, eval_episodes=1,
                   checkpoint_every=100)
    res = train_run(spec, tmp_path / "run")
    assert res["steps"] >= 200
    health = res["health"]
    assert health["tp"] + health["fp"] + health["fn"] + health["tn"] >= 200
    assert 0.0 <= health["agreement"] <= 1.0
    ev = evaluate_run(tmp_path / "run", episodes=1, progress=False)
    # the tiny T-CNN has a progress head, so the progress reward is scored too
    assert set(ev["mean_return"]) == {"dense", "sparse", "visual-dense", "visual-sparse",
                                      "visual-progress", "visual-logit"}
    assert ev["test_ms_per_step"] > 0


def test_visual_progress_reward(tmp_path, clf_path):
    """A visual-progress run trains, and its test returns (its own, and the success-head
    rewards') equal those computed independently from the classifier on re-rendered frames."""
    spec = RunSpec(task="pendulum", algo="sac", reward="visual-progress", seed=0, steps=120,
                   classifier=clf_path, overrides=TINY["sac"], eval_every=60, eval_episodes=1,
                   checkpoint_every=60)
    assert train_run(spec, tmp_path / "run")["steps"] == 120
    episodes = 2
    ev = evaluate_run(tmp_path / "run", episodes=episodes, progress=False)
    clf = SuccessClassifier.load(clf_path)
    model = SAC.load(tmp_path / "run" / "model.zip", device="cpu")
    env = env_factory(spec)()  # TaskEnv with a visual reward: each step's frame in info
    want: dict[str, list[float]] = {"visual-progress": [], "visual-dense": [],
                                    "visual-sparse": [], "from-success-head": []}
    for i in range(episodes):
        obs, _ = env.reset(seed=TEST_EPISODE_SEED + i)
        frames, done = [], False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            frames.append(info["frame"])
            done = term or trunc
        x = np.stack(frames)
        prog, p = clf.predict_progress(x), clf.predict(x)
        want["visual-progress"].append(float((np.clip(prog, 0, 1) - 1).sum()))
        want["visual-dense"].append(float((2 * p - 1).sum()))
        want["visual-sparse"].append(float(np.where(p >= clf.threshold, 0, -1).sum()))
        want["from-success-head"].append(float((p - 1).sum()))
    env.close()
    got = ev["mean_return"]
    for name in ("visual-progress", "visual-dense", "visual-sparse"):
        assert got[name] == pytest.approx(np.mean(want[name]), abs=1e-3), name
    # the test can tell the heads apart: the success head would give another return
    assert abs(got["visual-progress"] - np.mean(want["from-success-head"])) > 0.1


def test_visual_wrapper_rewards_and_checker(clf_path):
    clf = SuccessClassifier.load(clf_path)
    task = get_task("pendulum")
    env = VisualReward(TaskEnv(task.make_env(), task, "visual-dense"), clf, "visual-dense")
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.zeros(1, dtype=np.float32))
    assert r == pytest.approx(2 * info["success_prob"] - 1, abs=1e-6)
    assert "frame" not in info and "oracle_measure" in info
    sparse = VisualReward(TaskEnv(task.make_env(), task, "visual-sparse"), clf, "visual-sparse")
    sparse.reset(seed=0)
    _, r, _, _, info = sparse.step(np.zeros(1, dtype=np.float32))
    assert r == (0.0 if info["success_prob"] >= clf.threshold else -1.0)


def test_vec_wrapper_scores_all_envs_in_one_forward(clf_path):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from visreward.rewards import VecVisualReward

    clf = SuccessClassifier.load(clf_path)
    calls = []
    original = clf.predict_heads

    def counting(frames):
        calls.append(len(frames))
        return original(frames)

    clf.predict_heads = counting  # type: ignore[method-assign]
    task = get_task("pendulum")
    venv = VecVisualReward(DummyVecEnv([lambda: TaskEnv(task.make_env(), task, "visual-dense")
                                        for _ in range(3)]), clf, "visual-dense")
    venv.seed(0)
    venv.reset()
    _, rewards, _, infos = venv.step(np.zeros((3, 1), dtype=np.float32))
    assert calls == [3]
    for r, info in zip(rewards, infos, strict=True):
        assert r == pytest.approx(2 * info["success_prob"] - 1, abs=1e-6)
        assert "frame" not in info
    venv.close()


def test_classifier_of_another_task_is_refused(tmp_path, clf_path):
    spec = RunSpec(task="reacher", algo="sac", reward="visual-dense", seed=0, steps=10,
                   classifier=clf_path)
    with pytest.raises(CheckpointError, match="pendulum"):
        train_run(spec, tmp_path / "r")
    assert not (tmp_path / "r").exists()
