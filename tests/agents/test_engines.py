"""The SBX (JAX) engine beside SB3: the same configs, callbacks, checkpoints, evaluation."""

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from visreward.agents import RunSpec
from visreward.agents.algos import build_model, check_hyperparams, hyperparams
from visreward.agents.engines import ENGINES, get_engine
from visreward.agents.evaluate import evaluate_run
from visreward.agents.spec import make_vec_env
from visreward.agents.train import train_run
from visreward.errors import ConfigError, UnknownNameError

from .test_agents import TINY
from .test_visual import clf_path  # noqa: F401  (the tiny T-CNN fixture)

pytest.importorskip("sbx", reason="the sbx engine is installed by scripts/setup.sh")


def sbx_spec(algo, reward="dense", steps=200, classifier=None, **kw):
    return RunSpec(task="pendulum", algo=algo, reward=reward, seed=0, steps=steps,
                   classifier=classifier, overrides=TINY[algo], eval_every=100,
                   eval_episodes=1, checkpoint_every=100, engine="sbx", **kw)


@pytest.mark.parametrize("algo", ["ddpg", "td3", "sac", "ppo"])
@pytest.mark.parametrize("reward", ["dense", "visual-dense"])
def test_every_algorithm_trains_and_evaluates_on_sbx(tmp_path, clf_path, algo, reward):  # noqa: F811
    clf = clf_path if reward == "visual-dense" else None
    out = tmp_path / "run"
    res = train_run(sbx_spec(algo, reward, classifier=clf), out)
    assert res["steps"] >= 200
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["spec"]["engine"] == "sbx"
    import sbx

    model = get_engine("sbx").algo_class(algo).load(out / "model.zip")
    assert isinstance(model, getattr(sbx, algo.upper()))
    if reward == "visual-dense":  # the reward-health monitor saw every visited state
        h = res["health"]
        assert h["tp"] + h["fp"] + h["fn"] + h["tn"] >= 200
    ev = evaluate_run(out, episodes=1, progress=False)
    assert ev["episodes"] == 1 and reward in ev["mean_return"]


def test_sbx_run_resumes_from_its_checkpoint_and_buffer(tmp_path):
    out = tmp_path / "run"
    train_run(sbx_spec("sac", steps=200), out)
    (out / "train.json").unlink()  # interrupted after its checkpoint at 200 steps
    res = train_run(sbx_spec("sac", steps=300), out, resume=True)
    assert res["resumed_from"] == 200 and res["steps"] == 300
    state = json.loads((out / "checkpoints" / "step-000000300" / "state.json").read_text())
    assert state["buffer_size"] == 300  # the buffer went on from the 200 it was saved with
    steps = [int(r.split(",")[0]) for r in (out / "curve.csv").read_text().split()[1:]]
    assert steps == [0, 100, 200, 300]


def test_sbx_sac_draws_each_action_in_one_call_with_sbxs_keys_and_values():
    """SBX's SAC here samples its action and its next noise key in one jitted call
    (visreward.agents.sbx_sac): the same keys and, bit for bit, the same actions as SBX's
    own policy (``reset_noise`` then ``sample_action``)."""
    from sbx.common.policies import BaseJaxPolicy

    from visreward.agents.sbx_sac import SACPolicy

    venv = make_vec_env(sbx_spec("sac"), 1, None)
    model = build_model("sac", venv, hyperparams("sac", "pendulum"), 0, engine="sbx")
    pol = model.policy
    assert type(pol) is SACPolicy
    obs = np.random.default_rng(0).normal(size=(20, 1, 3)).astype(np.float32)
    key = pol.key
    ours = [np.asarray(pol._predict(o)) for o in obs]
    ours_key = pol.key
    pol.key = key
    theirs = []
    for o in obs:  # what SBX's SACPolicy._predict does
        pol.reset_noise()
        theirs.append(np.asarray(BaseJaxPolicy.sample_action(pol.actor_state, o, pol.noise_key)))
    assert np.array_equal(np.asarray(ours_key), np.asarray(pol.key))
    assert all(np.array_equal(a, b) for a, b in zip(ours, theirs, strict=True))
    assert len({a.tobytes() for a in ours}) == len(ours)  # a fresh draw every step
    venv.close()


def test_action_noise_is_built_once_for_both_engines():
    from stable_baselines3.common.noise import NormalActionNoise

    spec = sbx_spec("td3")
    for engine in ("sb3", "sbx"):
        venv = make_vec_env(spec, 1, None)
        params = hyperparams("td3", "pendulum", {"action_noise_std": 0.2, **TINY["td3"]})
        model = build_model("td3", venv, params, 0, engine=engine)
        assert isinstance(model.action_noise, NormalActionNoise)
        assert np.allclose(model.action_noise._sigma, 0.2)


def test_engine_errors():
    with pytest.raises(UnknownNameError, match=r"unknown engine 'torch'.*Allowed: sb3, sbx"):
        RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=10, engine="torch")
    assert ENGINES.names() == ["sb3", "sbx"]
    # SBX's off-policy algorithms take use_sde but ignore it: refused by name
    with pytest.raises(ConfigError, match="engine 'sbx' does not implement use_sde=True"):
        check_hyperparams("sac", {"use_sde": True}, "sbx")
    check_hyperparams("sac", {"use_sde": True}, "sb3")
    # a key SBX does not take at all is named, with the engine
    with pytest.raises(ConfigError, match=r"on engine 'sbx'.*'optimize_memory_usage'"):
        check_hyperparams("sac", {"optimize_memory_usage": False}, "sbx")


def test_study_config_takes_the_engine():
    from visreward.study import parse_config

    ok = {"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"], "rewards": ["dense"],
          "seeds": [0], "steps": {"pendulum": 10}}
    assert parse_config({**ok, "engine": "sbx"}).engine == "sbx"
    with pytest.raises(ConfigError, match="engine: unknown engine 'torch'"):
        parse_config({**ok, "engine": "torch"})



def _train_in_a_process(out, cache):
    """A tiny SBX SAC run in its own process (its own JAX), with the cache ``cache``."""
    cmd = [sys.executable, "-m", "visreward.cli", "train", "--task", "pendulum", "--algo",
           "sac", "--engine", "sbx", "--reward", "dense", "--steps", "150", "--eval-every", "150",
           "--eval-episodes", "1", "--seed", "0", "--out", str(out), "--quiet",
           "learning_starts=100", "policy_kwargs={net_arch: [16, 16]}"]
    env = {**os.environ, "VISREWARD_JAX_CACHE": str(cache),
           "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0"}  # every program, not the slow
    r = subprocess.run(cmd, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    with (out / "curve.csv").open() as f:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]


def test_the_jax_compile_cache_is_filled_once_and_changes_nothing(tmp_path):
    """The first run fills the persistent compilation cache, the second loads from it, and
    both give the same curve; ``off`` leaves JAX without one."""
    cache = tmp_path / "jax-cache"
    first = _train_in_a_process(tmp_path / "run0", cache)
    def updates():  # the cached SAC updates (SBX's jitted ``_train``)
        return sorted(p.name for p in cache.iterdir() if p.name.startswith("jit__train"))

    entries = updates()
    assert entries, "the update was not cached"
    assert _train_in_a_process(tmp_path / "run1", cache) == first
    assert updates() == entries  # loaded, not compiled again
    probe = ("from visreward.agents.engines import get_engine; get_engine('sbx')"
             ".algo_class('sac'); import jax; print(jax.config.jax_compilation_cache_dir)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         env={**os.environ, "VISREWARD_JAX_CACHE": "off"}, check=True)
    assert out.stdout.strip() in ("None", "")
