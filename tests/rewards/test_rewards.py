"""The reward registry's transforms, the classifier's own threshold, and the heads a visual
reward reads (fake classifiers with known outputs, and an untrained tiny T-CNN)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch

from visreward.agents.callbacks import RewardHealth
from visreward.agents.evaluate import episode_returns
from visreward.classifiers import SuccessClassifier, build_model
from visreward.rewards import (
    REWARDS,
    RewardSpec,
    TaskEnv,
    VecVisualReward,
    VisualReward,
    get_reward,
    head_outputs,
    reward_order,
)
from visreward.tasks import get_task

from ..classifiers.helpers import TINY_CNN, TINY_TCNN


class FakeClassifier:
    """A ``FrameClassifier`` answering ``prob`` and ``progress`` for every frame."""

    def __init__(self, prob: float, progress: float | None, threshold: float) -> None:
        self.prob, self.progress, self._threshold = prob, progress, threshold
        self.calls: list[int] = []

    @property
    def threshold(self) -> float:
        return self._threshold

    def predict_heads(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        self.calls.append(len(frames))
        n = len(frames)
        prog = None if self.progress is None else np.full(n, self.progress, np.float32)
        return np.full(n, self.prob, np.float32), prog

    def predict(self, frames: np.ndarray) -> np.ndarray:
        raise AssertionError("the wrappers read both heads through predict_heads")

    def predict_progress(self, frames: np.ndarray) -> np.ndarray:
        raise AssertionError("the wrappers read both heads through predict_heads")


def _step(reward: str, clf: FakeClassifier) -> tuple[float, dict[str, Any]]:
    task = get_task("pendulum")
    env = VisualReward(TaskEnv(task.make_env(), task, reward), clf, reward)
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.zeros(1, dtype=np.float32))
    env.close()
    return float(r), info


def test_every_visual_reward_registers_a_transform():
    for name in REWARDS:
        spec = get_reward(name)
        assert (spec.transform is not None) == spec.visual, name
        assert bool(spec.info_key) == spec.oracle, name
        assert (spec.constant is not None) == (not spec.visual and not spec.oracle), name
    out = np.array([0.0, 0.3, 0.6, 1.0], np.float32)
    np.testing.assert_allclose(get_reward("visual-dense").reward(out, 0.5), 2 * out - 1)
    assert get_reward("visual-sparse").reward(out, 0.5).tolist() == [-1, -1, 0, 0]
    assert get_reward("visual-sparse").reward(out, 0.7).tolist() == [-1, -1, -1, 0]
    np.testing.assert_allclose(get_reward("visual-progress").reward(np.array([-0.5, 0.25, 2.0]),
                                                                    0.5), [-1.0, -0.75, 0.0])
    with pytest.raises(ValueError, match="not a visual reward"):
        get_reward("dense").reward(out, 0.5)


def test_visual_logit_keeps_the_grading_that_saturates_2p_minus_1():
    logit = get_reward("visual-logit")
    far, near = np.array([1e-4], np.float32), np.array([1e-2], np.float32)
    dense = get_reward("visual-dense")
    # 2P - 1 differs by 0.02 between these; the log-odds by log(99) - log(9999) / 10 = 0.46
    assert dense.reward(near, 0.5)[0] - dense.reward(far, 0.5)[0] < 0.02
    assert logit.reward(near, 0.5)[0] - logit.reward(far, 0.5)[0] == pytest.approx(
        (np.log(0.01 / 0.99) - np.log(1e-4 / (1 - 1e-4))) / 10, rel=1e-4)
    p = np.array([0.0, 1e-3, 0.3, 0.5, 0.7, 1.0], np.float32)
    r = logit.reward(p, 0.5)
    assert r.dtype == np.float32 and r[0] == -1.0 and r[-1] == 1.0 and r[3] == 0.0
    assert np.all(np.diff(r) > 0)
    # the centre is the classifier's own threshold, so r >= 0 exactly where visual-sparse is 0
    out = np.array([0.1, 0.5, 0.69, 0.7, 0.9], np.float32)
    sparse = get_reward("visual-sparse")
    np.testing.assert_array_equal(logit.reward(out, 0.7) >= 0, sparse.reward(out, 0.7) == 0)


def test_tables_and_plots_list_the_builtin_rewards_first():
    order = reward_order()
    assert order[:4] == ("dense", "sparse", "visual-dense", "visual-sparse")
    assert set(order) == set(REWARDS.names()) and len(order) == len(set(order))


def test_a_new_reward_brings_its_own_transform():
    spec = RewardSpec("visual-cubed", True, transform=lambda out, thr: out**3 - thr)
    assert spec.reward(np.array([2.0]), 0.5).tolist() == [7.5]
    with pytest.raises(ValueError, match="needs a transform"):
        RewardSpec("visual-none", True)
    with pytest.raises(ValueError, match="needs an info_key"):
        RewardSpec("oracle-none", False)
    with pytest.raises(ValueError, match="head must be one of"):
        RewardSpec("visual-x", True, head="value", transform=lambda out, thr: out)


@pytest.mark.parametrize("threshold, expect", [(0.7, -1.0), (0.55, 0.0)])
def test_visual_sparse_cuts_at_the_classifiers_threshold(threshold, expect):
    r, info = _step("visual-sparse", FakeClassifier(0.6, None, threshold))
    assert info["success_prob"] == pytest.approx(0.6)
    assert r == expect


def test_progress_reward_keeps_success_prob_from_the_success_head():
    clf = FakeClassifier(0.9, 0.25, 0.5)
    r, info = _step("visual-progress", clf)
    assert clf.calls == [1]  # both heads from one forward
    assert info["success_prob"] == pytest.approx(0.9)
    assert info["progress"] == pytest.approx(0.25)
    assert r == pytest.approx(0.25 - 1.0)
    # a success-head reward sees the progress head too, but is not rewarded by it
    r, info = _step("visual-dense", FakeClassifier(0.9, 0.25, 0.5))
    assert r == pytest.approx(0.8) and info["progress"] == pytest.approx(0.25)


def test_vec_wrapper_reads_both_heads_in_one_forward():
    from stable_baselines3.common.vec_env import DummyVecEnv

    task = get_task("pendulum")
    clf = FakeClassifier(0.2, 0.75, 0.1)
    venv = VecVisualReward(DummyVecEnv([lambda: TaskEnv(task.make_env(), task, "visual-progress")
                                        for _ in range(2)]), clf, "visual-progress")
    venv.seed(0)
    venv.reset()
    _, rewards, _, infos = venv.step(np.zeros((2, 1), dtype=np.float32))
    assert clf.calls == [2]
    np.testing.assert_allclose(rewards, [-0.25, -0.25])
    assert [i["success_prob"] for i in infos] == pytest.approx([0.2, 0.2])
    assert [i["progress"] for i in infos] == pytest.approx([0.75, 0.75])
    venv.close()
    sparse = VecVisualReward(DummyVecEnv([lambda: TaskEnv(task.make_env(), task,
                                                          "visual-sparse")]), clf, "visual-sparse")
    sparse.seed(0)
    sparse.reset()
    _, rewards, _, _ = sparse.step(np.zeros((1, 1), dtype=np.float32))
    assert rewards.tolist() == [0.0]  # 0.2 >= the classifier's threshold 0.1
    sparse.close()


def test_monitored_episode_return_is_the_visual_return():
    """SB3 logs ``ep_rew_mean`` from the Monitor's ``info["episode"]``: a visual run's must be
    the visual reward's sum, not the envs' placeholder zeros."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    task = get_task("pendulum").with_threshold(0.15)
    clf = FakeClassifier(0.2, None, 0.5)
    venv = VecVisualReward(DummyVecEnv([lambda: Monitor(TaskEnv(task.make_env(), task,
                                                                "visual-dense"))]),
                           clf, "visual-dense")
    venv.seed(0)
    venv.reset()
    episodes = []
    for _ in range(2 * task.episode_steps):
        _, _, dones, infos = venv.step(np.zeros((1, 1), dtype=np.float32))
        episodes += [infos[0]["episode"] for d in dones if d]
    venv.close()
    assert len(episodes) == 2
    for ep in episodes:  # two whole episodes at 2 * 0.2 - 1 per step
        assert ep["r"] == pytest.approx(-0.6 * task.episode_steps, rel=1e-5)
        assert ep["l"] == task.episode_steps


def test_progress_reward_refuses_a_classifier_without_progress_head():
    with pytest.raises(ValueError, match="progress head"):
        _step("visual-progress", FakeClassifier(0.5, None, 0.5))


def test_reward_health_decides_at_the_given_threshold(tmp_path):
    infos = [{"success_prob": 0.6, "oracle_success": True},
             {"success_prob": 0.8, "oracle_success": False},
             {"success_prob": 0.3, "oracle_success": False}]
    counts = {}
    for threshold in (0.5, 0.7):
        cb = RewardHealth(tmp_path / "health.csv", every=1000, threshold=threshold)
        cb.locals = {"infos": infos, "rewards": np.zeros(3)}
        cb.num_timesteps = 1
        cb._on_step()
        counts[threshold] = cb.counts.tolist()  # tp fp fn tn
    assert counts[0.5] == [1, 1, 0, 1]
    assert counts[0.7] == [0, 1, 1, 1]


def test_episode_returns_use_each_rewards_own_code():
    infos = [{"oracle_dense": -0.5, "oracle_sparse": -1.0, "success_prob": 0.6, "progress": 0.5},
             {"oracle_dense": -0.1, "oracle_sparse": 0.0, "success_prob": 0.9, "progress": 1.5}]
    own = get_reward("visual-dense")
    got = episode_returns(infos, own, own_return=123.0, threshold=0.7)
    assert got == pytest.approx({"dense": -0.6, "sparse": -1.0, "visual-dense": 123.0,
                                 "visual-sparse": -1.0, "visual-progress": -0.5,
                                 "visual-logit": (np.log(0.6 / 0.4) + np.log(0.9 / 0.1)
                                                  - 2 * np.log(0.7 / 0.3)) / 10})
    no_progress = [{k: v for k, v in i.items() if k != "progress"} for i in infos]
    assert "visual-progress" not in episode_returns(no_progress, own, 0.0, 0.7)
    oracle = episode_returns(infos, get_reward("dense"), -0.6, threshold=None)
    assert set(oracle) == {"dense", "sparse"}


@pytest.mark.parametrize("cfg", [TINY_TCNN, TINY_CNN], ids=["tcnn", "cnn"])
def test_predict_heads_is_predict_and_predict_progress_in_every_engine(cfg):
    frames = np.random.default_rng(0).integers(0, 256, (5, 160, 160, 3), dtype=np.uint8)
    torch.manual_seed(0)
    model = build_model(cfg)
    outs = {}
    for engine in ("torch", "onnx"):
        clf = SuccessClassifier.from_model(model, arch=cfg.kind, task={"name": "x"},
                                           engine=engine, num_threads=1)
        prob, prog = clf.predict_heads(frames)
        np.testing.assert_allclose(prob, clf.predict(frames), atol=1e-6)
        assert prob.shape == (5,) and prob.dtype == np.float32
        if clf.has_progress:
            assert prog is not None and prog.dtype == np.float32
            np.testing.assert_allclose(prog, clf.predict_progress(frames), atol=1e-6)
            assert set(head_outputs(clf, frames)) == {"success", "progress"}
        else:
            assert prog is None and set(head_outputs(clf, frames)) == {"success"}
        outs[engine] = (prob, prog)
    np.testing.assert_allclose(outs["onnx"][0], outs["torch"][0], atol=1e-5)
    if outs["torch"][1] is not None:
        np.testing.assert_allclose(outs["onnx"][1], outs["torch"][1], atol=1e-5)


def test_constant_reward_reads_neither_classifier_nor_oracle():
    """The control: -1 on every step, whatever the state; an info without any oracle field
    scores the same, and the env returns it wherever the arm is."""
    spec = get_reward("constant")
    assert not spec.visual and not spec.oracle
    assert spec.step_reward({}) == -1.0
    assert spec.step_reward({"oracle_dense": 0.0, "oracle_sparse": 0.0}) == -1.0
    task = get_task("reacher")
    env = TaskEnv(task.make_env(), task, "constant")
    env.reset(seed=0)
    rewards, measures = [], []
    for _ in range(20):
        _, r, _, _, info = env.step(env.action_space.sample())
        rewards.append(r)
        measures.append(info["oracle_measure"])
    env.close()
    assert set(rewards) == {-1.0} and np.ptp(measures) > 0  # the state moved, the reward not
    with pytest.raises(ValueError, match="is visual"):
        get_reward("visual-sparse").step_reward({})
    with pytest.raises(ValueError, match="one of them"):
        RewardSpec("both", False, info_key="oracle_dense", constant=-1.0)
