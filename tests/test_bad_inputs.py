"""Every bad input gets one clear error naming the bad value, before any long work."""

import json

import pytest
import torch
import yaml

from visreward.cli import main
from visreward.errors import ConfigError
from visreward.study import parse_config

OK = {"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"], "rewards": ["dense"],
      "seeds": [0], "steps": {"pendulum": 10}}
TINY = ["learning_starts=50", "batch_size=32", "policy_kwargs={net_arch: [16]}"]


def run(capsys, *argv):
    code = main(list(argv))
    return code, capsys.readouterr().err


def train_args(out, *extra):
    return ["train", "--task", "pendulum", "--algo", "sac", "--reward", "dense", "--steps",
            "100", "--eval-every", "100", "--eval-episodes", "1", "--quiet", "--out", str(out),
            *extra, *TINY]


def test_out_folder_that_cannot_be_made(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    code, err = run(capsys, *train_args(tmp_path / "file" / "run"))
    assert code == 2 and "run folder" in err and "cannot be made" in err and "file" in err
    code, err = run(capsys, "study", "run", "quick", "--out", str(tmp_path / "file" / "s"))
    assert code == 2 and "study folder" in err and "cannot be made" in err


@pytest.mark.parametrize("value", ["0", "-1"])
def test_threshold_must_be_positive(tmp_path, capsys, value):
    code, err = run(capsys, *train_args(tmp_path / "r", "--threshold", value))
    assert code == 2 and "threshold must be" in err and value in err
    assert not (tmp_path / "r").exists()
    code, err = run(capsys, "demos", "collect", "--task", "pendulum", "--threshold", value,
                    "--out", str(tmp_path / "d.h5"))
    assert code == 2 and "threshold must be > 0" in err


@pytest.mark.parametrize("change, fragment", [
    ({"seeds": [-1]}, "seeds must be integers >= 0, got [-1]"),
    ({"seeds": [0, 0]}, "seeds must not repeat"),
    ({"name": "../x"}, "name must be letters, digits"),
    ({"name": "a/b"}, "got 'a/b'"),
    ({"overrides": {"sac": {"learning_rat": 1e-3}}},
     "overrides['sac']: unknown sac hyperparameter(s): 'learning_rat' (did you mean "
     "'learning_rate'?)"),
    ({"overrides": {"sacc": {}}}, "overrides: unknown algorithm 'sacc'. Did you mean 'sac'?"),
    ({"overrides": {"sac": {"action_noise": "pink"}}},
     "action_noise must be one of normal, ou or null, got 'pink'"),
    ({"overrides": {"ppo": {"action_noise": "normal"}}}, "action_noise is for off-policy"),
    ({"tasks": ["pendulm"], "steps": {"pendulm": 10}},
     "tasks: unknown task 'pendulm'. Did you mean 'pendulum'?"),
    ({"engine": "sbx", "demo_ratio": [0.5], "overrides": {"sac": {"bc_decay_steps": 500}}},
     "overrides['sac']: bc_decay_steps=500 decays the BC term, and bc_weight is 0"),
    ({"overrides": {"sac": {"bc_decay_steps": 2.5}}},
     "bc_decay_steps must be an integer >= 0, got 2.5"),
])
def test_study_config_errors(tmp_path, capsys, change, fragment):
    with pytest.raises(ConfigError) as err:
        parse_config({**OK, **change})
    assert fragment in str(err.value)
    # the CLI says the same in one line of error, and nothing is written
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({**OK, **change}))
    code, err_text = run(capsys, "study", "run", str(path), "--out", str(tmp_path / "s"))
    assert code == 2 and fragment in err_text and not (tmp_path / "s").exists()


def test_overrides_are_checked_on_top_of_the_demonstration_recipe():
    """A key that needs another finds it in the task's packaged recipe: Fetch's has a BC
    term, so its weight may decay (Pendulum's has none: refused above)."""
    cfg = parse_config({**OK, "tasks": ["fetch-reach"], "steps": {"fetch-reach": 10},
                        "engine": "sbx", "demo_ratio": [0.5],
                        "overrides": {"sac": {"bc_decay_steps": 500, "bc_qfilter": True}}})
    assert cfg.overrides["sac"]["bc_decay_steps"] == 500


def test_a_config_built_in_code_is_validated():
    from visreward.study import StudyConfig

    with pytest.raises(ConfigError, match="seeds must not repeat"):
        StudyConfig(name="x", tasks=("pendulum",), algorithms=("sac",), rewards=("dense",),
                    seeds=(1, 1), steps={"pendulum": 10})


def test_ou_action_noise_is_real_noise():
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    from visreward.agents import RunSpec
    from visreward.agents.algos import build_model, hyperparams
    from visreward.agents.spec import make_vec_env

    spec = RunSpec(task="pendulum", algo="td3", reward="dense", seed=0, steps=10)
    venv = make_vec_env(spec, 1, None)
    params = hyperparams("td3", "pendulum", {"action_noise": "ou", "action_noise_std": 0.3})
    model = build_model("td3", venv, params, 0)
    assert isinstance(model.action_noise, OrnsteinUhlenbeckActionNoise)
    assert float(model.action_noise._sigma[0]) == pytest.approx(0.3)


def test_torch_threads_reach_the_run(tmp_path, capsys):
    before = torch.get_num_threads()
    try:
        code, err = run(capsys, *train_args(tmp_path / "r", "--torch-threads", "2"))
        assert code == 0, err
        assert json.loads((tmp_path / "r" / "train.json").read_text())["torch_threads"] == 2
    finally:
        torch.set_num_threads(before)


def test_truncated_model_is_named(tmp_path, capsys):
    out = tmp_path / "r"
    code, err = run(capsys, *train_args(out))
    assert code == 0, err
    data = (out / "model.zip").read_bytes()
    (out / "model.zip").write_bytes(data[: len(data) // 2])
    code, err = run(capsys, "evaluate", str(out), "--episodes", "1", "--quiet")
    assert code == 2 and "model.zip" in err and "cannot be loaded as a sac model" in err


def test_evaluate_warns_about_a_foreign_run(tmp_path, capsys):
    out = tmp_path / "r"
    assert run(capsys, *train_args(out))[0] == 0
    cfg = json.loads((out / "config.json").read_text())
    assert set(cfg["written_by"]) == {"user", "host"}
    code, err = run(capsys, "evaluate", str(out), "--episodes", "1", "--quiet")
    assert code == 0 and "may not be yours" not in err
    cfg["written_by"] = {"user": "mallory", "host": "elsewhere"}
    (out / "config.json").write_text(json.dumps(cfg))
    code, err = run(capsys, "evaluate", str(out), "--episodes", "1", "--quiet")
    assert code == 0 and "may not be yours" in err and "'mallory' on 'elsewhere'" in err
    assert "unpickles" in err
