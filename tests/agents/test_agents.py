import csv
import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from visreward.agents import RunSpec, hyperparams, parse_overrides
from visreward.agents.evaluate import evaluate_run
from visreward.agents.spec import env_factory, load_run
from visreward.agents.train import train_run
from visreward.cli import main
from visreward.errors import ConfigError, UnknownNameError
from visreward.rewards import TaskEnv, get_reward
from visreward.tasks import get_task

TINY = {
    "sac": {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16]}},
    "td3": {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16]}},
    "ddpg": {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16]}},
    "ppo": {"n_envs": 2, "n_steps": 64, "batch_size": 32, "n_epochs": 1,
            "policy_kwargs": {"net_arch": [16]}},
}


def tiny_spec(algo, reward="dense", steps=200, task="pendulum", **kw):
    return RunSpec(task=task, algo=algo, reward=reward, seed=0, steps=steps,
                   overrides=TINY[algo], eval_every=100, eval_episodes=1,
                   checkpoint_every=100, **kw)


@pytest.mark.parametrize("algo", ["ddpg", "td3", "sac", "ppo"])
@pytest.mark.parametrize("reward", ["dense", "sparse"])
def test_oracle_train_and_evaluate(tmp_path, algo, reward):
    out = tmp_path / "run"
    res = train_run(tiny_spec(algo, reward), out)
    assert res["steps"] >= 200
    for name in ("config.json", "curve.csv", "model.zip", "train.json"):
        assert (out / name).exists(), name
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["spec"]["algo"] == algo and "versions" in cfg and "git_commit" in cfg
    rows = list(csv.DictReader((out / "curve.csv").open()))
    assert [int(r["step"]) for r in rows][:3] == [0, 100, 200]  # step 0: before any RL
    ev = evaluate_run(out, episodes=2, progress=False)
    assert 0.0 <= ev["success_rate"] <= 1.0 and 1 <= ev["mean_episode_length"] <= 100
    assert json.loads((out / "eval.json").read_text())["episodes"] == 2
    spec, model = load_run(out)
    assert spec == tiny_spec(algo, reward) and type(model).__name__.endswith(algo.upper())
    (out / "model.zip").rename(out / "moved.zip")  # a run folder without its model
    with pytest.raises(ConfigError, match="holds no finished run"):
        load_run(out)


def test_fetch_dict_observations_are_flattened(tmp_path):
    import copy

    spec = tiny_spec("sac", steps=120, task="fetch-reach")
    before = copy.deepcopy(spec.overrides)
    res = train_run(spec, tmp_path / "f")
    assert res["steps"] == 120
    assert spec.overrides == before  # SB3 must not edit the run's hyperparameters
    env = env_factory(tiny_spec("sac", task="fetch-reach"))()
    assert isinstance(env.observation_space, gym.spaces.Box)


def test_resume_continues_from_checkpoint(tmp_path):
    out = tmp_path / "run"
    train_run(tiny_spec("sac", steps=200), out)
    # what a kill -9 during the next checkpoint and a results write would leave
    (out / "checkpoints" / ".step-000000300.ab12.tmp").mkdir()
    (out / "checkpoints" / ".step-000000300.ab12.tmp" / "model.zip").write_bytes(b"PK")
    (out / ".curve.csv.cd34.tmp.csv").write_text("step,")
    res = train_run(tiny_spec("sac", steps=400), out, resume=True)
    assert not [p for p in out.rglob("*") if ".tmp" in p.name]
    assert res["resumed_from"] == 200 and res["steps"] == 400
    steps = [int(r["step"]) for r in csv.DictReader((out / "curve.csv").open())]
    assert steps == [0, 100, 200, 300, 400]  # no second step-0 point on resume
    with pytest.raises(ConfigError, match="already holds a run"):
        train_run(tiny_spec("sac", steps=400), out)
    # resuming a finished run returns its record untouched
    again = train_run(tiny_spec("sac", steps=400), out, resume=True)
    assert again == res
    with pytest.raises(ConfigError, match="holds another run"):
        train_run(tiny_spec("td3", steps=400), out, resume=True)


def test_a_run_whose_classifier_moved_with_its_folder_is_the_same_run(tmp_path):
    """A resumed run names its classifier as the study store's digest does: by file name,
    so a moved study folder's runs go on; two different files of one name are two runs."""
    from dataclasses import replace

    from visreward.agents.train import same_spec

    old, new, other = (tmp_path / d / "pendulum-tcnn.pt" for d in ("old", "moved", "other"))
    for p, data in ((new, b"weights"), (other, b"other weights")):
        p.parent.mkdir()
        p.write_bytes(data)
    spec = RunSpec(task="pendulum", algo="sac", reward="visual-dense", seed=0, steps=20,
                   classifier=str(new), tag="tcnn")
    stored = replace(spec, classifier=str(old), steps=10).to_dict()
    assert same_spec(stored, spec)  # its old folder is gone: the name decides
    old.parent.mkdir()
    old.write_bytes(b"weights")
    assert same_spec(stored, spec)  # a copy: the same bytes
    assert not same_spec(replace(spec, classifier=str(other)).to_dict(), spec)
    assert not same_spec(replace(spec, classifier=str(tmp_path / "x.pt")).to_dict(), spec)
    oracle = RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=20)
    assert same_spec(replace(oracle, steps=10).to_dict(), oracle)  # no classifier on either


def test_resume_accepts_a_spec_stored_before_a_field_was_added(tmp_path):
    # a run folder from before RunSpec gained `tag`: its config.json has no "tag" key
    out = tmp_path / "run"
    train_run(tiny_spec("sac", steps=200), out)
    cfg = json.loads((out / "config.json").read_text())
    del cfg["spec"]["tag"]
    (out / "config.json").write_text(json.dumps(cfg))
    (out / "train.json").unlink()  # interrupted: resume from the checkpoint
    res = train_run(tiny_spec("sac", steps=300), out, resume=True)
    assert res["resumed_from"] == 200 and res["steps"] == 300


def test_task_env_passes_checkers():
    task = get_task("reacher")
    env = TaskEnv(task.make_env(render=False), task, "dense")
    check_env(env, skip_render_check=True)
    sb3_check_env(TaskEnv(task.make_env(render=False), task, "sparse"), warn=False)
    env.reset(seed=0)
    _, r, _, _, info = env.step(env.action_space.sample())
    assert r == info["oracle_dense"] == -info["oracle_measure"]
    assert info["oracle_sparse"] in (0.0, -1.0)


def test_bad_input_errors():
    with pytest.raises(UnknownNameError, match="Did you mean 'td3'"):
        tiny_spec("td3").__class__(task="pendulum", algo="td4", reward="dense", seed=0, steps=1)
    with pytest.raises(UnknownNameError, match="Did you mean 'visual-dense'"):
        get_reward("visual-dens")
    with pytest.raises(ConfigError, match="give a classifier"):
        RunSpec(task="pendulum", algo="sac", reward="visual-dense", seed=0, steps=10)
    with pytest.raises(ConfigError, match="steps must be a positive integer, got -5"):
        RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=-5)
    with pytest.raises(ConfigError, match="not of the form key=value"):
        parse_overrides(["learning_rate"])
    assert parse_overrides(["learning_rate=1e-3", "policy_kwargs={net_arch: [8]}"]) == {
        "learning_rate": 1e-3, "policy_kwargs": {"net_arch": [8]}}
    assert parse_overrides(["x=__import__('os')"]) == {"x": "__import__('os')"}  # a string


def test_unknown_hyperparameter_is_named_before_any_file(tmp_path):
    spec = RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=10,
                   overrides={"learning_rat": 0.1})
    with pytest.raises(ConfigError, match="'learning_rat' \\(did you mean 'learning_rate'"):
        train_run(spec, tmp_path / "r")
    assert not (tmp_path / "r").exists()


def test_hyperparams_layering():
    hp = hyperparams("sac", "pendulum", {"batch_size": 8})
    assert hp["learning_rate"] == 0.001 and hp["batch_size"] == 8
    reacher = hyperparams("sac", "reacher")  # the task's (tuned) keys over the default's
    assert reacher["learning_rate"] == pytest.approx(2.5856e-3, rel=1e-4)
    assert reacher["reward_scale"] == 20 and reacher["batch_size"] == 256


def test_cli_train_errors(tmp_path, capsys):
    assert main(["train", "--task", "pendulum", "--algo", "sac", "--reward", "visual-dense",
                 "--steps", "10", "--out", str(tmp_path / "r")]) == 2
    assert "classifier" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_frames_in_info_belong_to_the_terminal_step():
    """In a vector env the terminal step's frame is rendered before the auto-reset."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    task = get_task("reacher")

    def make():
        return TaskEnv(task.make_env(), task, "visual-dense")

    venv = DummyVecEnv([make])
    venv.seed(0)
    venv.reset()
    act = np.zeros((1, 2), dtype=np.float32)
    for _t in range(100):
        _, _, dones, infos = venv.step(act)
    assert dones[0]
    last = infos[0]["frame"]
    # the first frame of the next episode differs (new target), the terminal one is its own
    _, _, _, infos2 = venv.step(act)
    assert not np.array_equal(last, infos2[0]["frame"])
    assert infos[0]["terminal_observation"] is not None
    venv.close()


def test_health_summary_flags_exploitation(tmp_path):
    from visreward.agents.health import health_summary

    (tmp_path / "health.csv").write_text(
        "step,tp,fp,fn,tn,agreement,mean_visual_reward,mean_success_prob\n"
        "100,10,2,0,88,0.98,-0.8,0.1\n"
        "200,40,60,0,0,0.40,0.2,0.6\n")
    (tmp_path / "curve.csv").write_text("step,success_rate\n100,0.2\n200,0.2\n")
    h = health_summary(tmp_path)
    assert h["tp"] == 50 and h["fp"] == 62 and h["agreement"] == pytest.approx(138 / 200)
    assert h["exploitation_suspected"] and "60%" in h["exploitation_reasons"][0]
    (tmp_path / "health.csv").write_text(
        "step,tp,fp,fn,tn,agreement,mean_visual_reward,mean_success_prob\n"
        "100,10,2,0,88,0.98,-0.8,0.1\n"
        "200,90,5,0,5,0.95,0.7,0.9\n")
    (tmp_path / "curve.csv").write_text("step,success_rate\n100,0.2\n200,0.9\n")
    assert not health_summary(tmp_path)["exploitation_suspected"]
    # every visual success false, but a handful in the interval (7 of 5000 frames): no
    # state is being sought, so no flag; 60 of 5000 (1.2%) is one
    for fp, flagged in ((7, False), (60, True)):
        (tmp_path / "health.csv").write_text(
            "step,tp,fp,fn,tn,agreement,mean_visual_reward,mean_success_prob\n"
            "5000,0,0,0,5000,1.0,-0.99,0.01\n"
            f"10000,0,{fp},0,{5000 - fp},{1 - fp / 5000},-0.98,0.02\n")
        (tmp_path / "curve.csv").write_text("step,success_rate\n5000,0.0\n10000,0.0\n")
        h = health_summary(tmp_path)
        assert h["last_false_success_share"] == 1.0
        assert h["last_false_success_frames"] == pytest.approx(fp / 5000)
        assert h["exploitation_suspected"] is flagged, fp
    # a progress-head reward: P agrees everywhere, but the head stops ranking nearer states
    # higher where the policy goes (rho below PROGRESS_RHO_MIN, reward rising): flagged
    # (the median over the intervals: 0.70, 0.61, X)
    for rho, flagged in (("0.61", False), ("0.05", True), ("", False)):
        (tmp_path / "health.csv").write_text(
            "step,tp,fp,fn,tn,agreement,mean_visual_reward,mean_success_prob,mean_progress,"
            "progress_rho\n"
            "5000,0,0,0,5000,1.0,-0.99,0.01,0.01,0.70\n"
            f"10000,0,0,0,5000,1.0,-0.90,0.01,0.10,{rho}\n"
            f"15000,0,0,0,5000,1.0,-0.80,0.01,0.20,{rho}\n")
        h = health_summary(tmp_path)
        assert h["exploitation_suspected"] is flagged, rho
        if flagged:
            assert "progress head's rank correlation" in h["exploitation_reasons"][0]


def test_health_flags_a_fall_of_success_only_beyond_chance(tmp_path):
    """Rule (a): oracle success falls more than 0.2 from its peak while the learned reward
    rises. At 20 episodes per point, 5/20 -> 0/20 (p = 0.024) is chance and 10/20 -> 2/20
    (p = 0.007) is not; without an episode count every such fall counts."""
    from visreward.agents.health import health_summary

    (tmp_path / "health.csv").write_text(
        "step,tp,fp,fn,tn,agreement,mean_visual_reward,mean_success_prob\n"
        "100,10,0,0,90,1.0,-0.9,0.1\n200,10,0,0,90,1.0,-0.8,0.1\n300,5,0,0,95,1.0,-0.7,0.1\n")
    for peak, last, flagged_at_20 in (("0.25", "0.0", False), ("0.5", "0.1", True)):
        (tmp_path / "curve.csv").write_text(f"step,success_rate\n100,0.0\n200,{peak}\n300,{last}\n")
        assert health_summary(tmp_path, 20)["exploitation_suspected"] is flagged_at_20, peak
        h = health_summary(tmp_path)
        assert h["exploitation_suspected"] and "oracle success fell" in h["exploitation_reasons"][0]


def test_ppo_envs_in_worker_processes(tmp_path):
    spec = RunSpec(task="reacher", algo="ppo", reward="dense", seed=0, steps=128,
                   overrides={**TINY["ppo"], "vec_env": "subproc"}, eval_every=128,
                   eval_episodes=1, checkpoint_every=128)
    assert train_run(spec, tmp_path / "run")["steps"] == 128
    bad = RunSpec(task="reacher", algo="ppo", reward="dense", seed=0, steps=128,
                  overrides={**TINY["ppo"], "vec_env": "threads"})
    with pytest.raises(ConfigError, match="vec_env must be"):
        train_run(bad, tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


def test_reward_scale_scales_training_rewards_only():
    from visreward.agents.spec import make_vec_env

    spec = tiny_spec("sac")
    plain, scaled = make_vec_env(spec, 1, None), make_vec_env(spec, 1, None, reward_scale=10)
    plain.seed(3)
    scaled.seed(3)
    plain.reset()
    scaled.reset()
    for _ in range(3):
        a = np.ones((1, 1), dtype=np.float32)
        _, r1, _, _ = plain.step(a)
        _, r2, _, _ = scaled.step(a)
        assert r2[0] == pytest.approx(10 * r1[0]) and r1[0] != 0
    with pytest.raises(ConfigError, match="reward_scale must be a number > 0"):
        train_run(RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=100,
                          overrides={**TINY["sac"], "reward_scale": 0}), "unused")


def test_curve_appends_in_an_old_files_columns(tmp_path):
    from visreward.agents.callbacks import CURVE_FIELDS, _append_csv

    path = tmp_path / "curve.csv"
    old = [f for f in CURVE_FIELDS if f != "mean_final_measure"]  # written before it existed
    path.write_text(",".join(old) + "\n" + ",".join("1" for _ in old) + "\n")
    _append_csv(path, CURVE_FIELDS, {f: 2 for f in CURVE_FIELDS})
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 2 and set(rows[1]) == set(old) and rows[1]["step"] == "2"


def test_the_curve_ends_with_the_final_model(tmp_path):
    """The last curve point scores the model that model.zip and the test episodes hold, not
    the one before SB3's last ``train()`` call (a UTD-3 Pusher run's last point read 0 of 20
    where its final model got 5 of the same 20)."""
    from visreward.agents.callbacks import run_oracle_episodes
    from visreward.agents.spec import CURVE_SEED

    spec = tiny_spec("sac", steps=200)
    out = tmp_path / "r"
    seen = []
    train_run(spec, out, on_curve=lambda row: seen.append(row["step"]) or True)
    assert seen == [100, 200]  # the held final point still goes to the hook (tune's pruner)
    last = list(csv.DictReader((out / "curve.csv").open()))[-1]
    assert int(last["step"]) == 200 and float(last["mean_train_length"]) == 100  # full episodes
    _, model = load_run(out)
    env = env_factory(spec, render=False)()
    *_, final = run_oracle_episodes(model, env, get_task("pendulum"), [CURVE_SEED])
    assert float(last["mean_final_measure"]) == pytest.approx(final[0], abs=1e-9)


def test_on_curve_false_stops_training(tmp_path):
    seen = []
    res = train_run(tiny_spec("sac", steps=300), tmp_path / "r",
                    on_curve=lambda row: seen.append(row["step"]) or False)
    assert seen == [100] and res["steps"] == 100 and res["stopped_early"] is True
    rows = list(csv.DictReader((tmp_path / "r" / "curve.csv").open()))
    # the step-0 point is not a pruning point: the hook sees 100 only
    assert [int(r["step"]) for r in rows] == [0, 100] and float(rows[1]["mean_final_measure"]) >= 0
