"""Training one run: ``visreward train`` (see :class:`~visreward.agents.spec.RunSpec`).

A run folder holds::

    config.json        spec, hyperparameters, command, package versions, git commit
    tb/                TensorBoard logs
    curve.csv          learning curve: oracle success rate of a short evaluation per interval
    health.csv         visual runs: visual-vs-oracle success decisions per interval
    checkpoints/       model.zip, replay_buffer.pkl, state.json (for --resume)
    model.zip          the final model
    train.json         written last: wall time, steps/s, reward-health summary
"""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from visreward.agents.algos import ALGORITHMS, build_model, check_hyperparams, hyperparams
from visreward.agents.callbacks import (
    Checkpoint,
    LearningCurve,
    RewardHealth,
    save_checkpoint,
    truncate_csv,
)
from visreward.agents.spec import (
    CURVE_SEED,
    RunSpec,
    env_factory,
    load_classifier,
    make_vec_env,
    write_json_atomic,
)
from visreward.errors import ConfigError
from visreward.provenance import provenance
from visreward.rewards import get_reward
from visreward.tasks import get_task


def _same_spec(old: dict[str, Any], new: RunSpec) -> bool:
    """Whether a stored spec (``config.json``) is ``new`` up to its step budget. Compared by
    :meth:`RunSpec.identity`, so a spec stored before a field was added (e.g. ``tag``) still
    matches while ``new`` holds that field's default."""
    try:
        stored = RunSpec.from_dict(dict(old)).identity()
    except TypeError:  # a field this version does not know
        return False
    want = new.identity()
    stored.pop("steps", None)
    want.pop("steps", None)
    return stored == want


FALSE_SUCCESS_LIMIT = 0.25
"""Share of visual "success" decisions that the oracle calls failures, past which (with the
learned reward rising) a run is flagged as exploiting its classifier."""


def health_summary(run_dir: Path) -> dict[str, Any]:
    """Agreement with the oracle overall, and an exploitation flag.

    A run is flagged when its learned (visual) reward rose while either (a) the oracle
    success rate fell by more than 0.2 after its peak, or (b) in the last interval more than
    ``FALSE_SUCCESS_LIMIT`` of the states the visual reward called successes were oracle
    failures (the policy found states the classifier wrongly rewards).
    """
    health, curve = run_dir / "health.csv", run_dir / "curve.csv"
    if not health.exists():
        return {}
    rows = list(csv.DictReader(health.open()))
    tot = {k: sum(int(r[k]) for r in rows) for k in ("tp", "fp", "fn", "tn")}
    n = sum(tot.values())
    out: dict[str, Any] = {**tot, "agreement": (tot["tp"] + tot["tn"]) / n if n else None}
    crows = list(csv.DictReader(curve.open())) if curve.exists() else []
    reasons = []
    if len(rows) >= 2:
        rewards = [float(r["mean_visual_reward"]) for r in rows]
        rising = rewards[-1] > rewards[0]
        last = rows[-1]
        called = int(last["tp"]) + int(last["fp"])
        false_share = int(last["fp"]) / called if called else 0.0
        out["last_false_success_share"] = round(false_share, 4)
        if rising and false_share > FALSE_SUCCESS_LIMIT:
            reasons.append(f"{false_share:.0%} of the visual successes in the last interval "
                           f"were oracle failures")
        if len(crows) >= 2:
            sr = [float(r["success_rate"]) for r in crows]
            peak = max(range(len(sr)), key=lambda i: sr[i])
            step_peak = int(crows[peak]["step"])
            before = [float(r["mean_visual_reward"]) for r in rows
                      if int(r["step"]) <= step_peak]
            if sr[-1] < sr[peak] - 0.2 and before and rewards[-1] > before[-1]:
                reasons.append(f"oracle success fell from {sr[peak]:.2f} to {sr[-1]:.2f} "
                               f"while the learned reward rose")
    out["exploitation_suspected"] = bool(reasons)
    out["exploitation_reasons"] = reasons
    return out


def train_run(
    spec: RunSpec,
    out: str | Path,
    *,
    resume: bool = False,
    n_envs: int | None = None,
    torch_threads: int | None = None,
    verbose: int = 0,
    command: list[str] | None = None,
) -> dict[str, Any]:
    """Train ``spec`` into folder ``out``; with ``resume``, continue from its checkpoint."""
    out = Path(out)
    task = get_task(spec.task, threshold=spec.threshold)
    params = hyperparams(spec.algo, spec.task, spec.overrides)
    check_hyperparams(spec.algo, params)
    vec_kind = params.get("vec_env", "dummy")
    if vec_kind not in ("dummy", "subproc"):
        raise ConfigError(f"vec_env must be 'dummy' or 'subproc', got {vec_kind!r}")
    if torch_threads:
        torch.set_num_threads(torch_threads)
    # fail early on a bad checkpoint; its engine is built here, with the threads just set,
    # so that the ONNX export is not timed as training
    classifier = load_classifier(spec)
    ckpt = out / "checkpoints"
    start_steps = 0
    if out.exists() and (out / "config.json").exists():
        old = json.loads((out / "config.json").read_text())["spec"]
        if not resume:
            if (out / "train.json").exists() or ckpt.exists():
                raise ConfigError(
                    f"run folder {str(out)!r} already holds a run; pass --resume "
                    f"to continue it or choose another --out"
                )
        elif not _same_spec(old, spec):
            raise ConfigError(
                f"run folder {str(out)!r} holds another run ({old}); "
                f"cannot resume it as {spec.to_dict()}"
            )
        done = out / "train.json"
        if resume and done.exists() and (out / "model.zip").exists():
            finished = json.loads(done.read_text())
            if int(finished["steps"]) >= spec.steps:
                return dict(finished)  # already trained to this budget (e.g. killed in eval)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(
        out / "config.json",
        {
            "spec": spec.to_dict(),
            "hyperparams": params,
            "command": command or sys.argv,
            **provenance(),
        },
    )

    n = int(n_envs or params.get("n_envs", 1))
    # subproc: each env steps and renders in its own process (the classifier stays here)
    venv = make_vec_env(spec, n, classifier, subprocess=vec_kind == "subproc")
    algo = ALGORITHMS.get(spec.algo)
    if resume and (ckpt / "state.json").exists():
        model = algo.cls.load(ckpt / "model.zip", env=venv, device="cpu")
        if isinstance(model, OffPolicyAlgorithm) and (ckpt / "replay_buffer.pkl").exists():
            model.load_replay_buffer(ckpt / "replay_buffer.pkl")
        start_steps = int(model.num_timesteps)
        for name in ("curve.csv", "health.csv"):
            truncate_csv(out / name, start_steps)
    else:
        model = build_model(spec.algo, venv, params, spec.seed, str(out / "tb"), verbose)
        for name in ("curve.csv", "health.csv"):
            (out / name).unlink(missing_ok=True)
    prior_wall = 0.0
    if (out / "checkpoints" / "wall.json").exists() and start_steps:
        prior_wall = float(json.loads((ckpt / "wall.json").read_text())["wall_s"])

    eval_env = env_factory(spec, render=False)()
    seeds = [CURVE_SEED + i for i in range(spec.eval_episodes)]
    curve = LearningCurve(out / "curve.csv", eval_env, task, spec.eval_every, seeds, prior_wall)
    t0 = time.perf_counter()

    def on_save(_step: int) -> None:
        write_json_atomic(ckpt / "wall.json", {"wall_s": prior_wall + time.perf_counter() - t0})

    callbacks: list[Any] = [curve, Checkpoint(ckpt, spec.checkpoint_every, on_save)]
    if get_reward(spec.reward).visual:
        callbacks.append(RewardHealth(out / "health.csv", spec.eval_every))
    remaining = spec.steps - start_steps
    if remaining > 0:
        model.learn(
            total_timesteps=remaining,
            callback=CallbackList(callbacks),
            reset_num_timesteps=start_steps == 0,
            tb_log_name="run",
            progress_bar=verbose > 0,
        )
    wall = prior_wall + time.perf_counter() - t0
    if curve.last_step != model.num_timesteps and remaining > 0:
        curve.num_timesteps = model.num_timesteps
        curve.record()  # the curve always ends at the final step
    save_checkpoint(model, ckpt)
    tmp = out / ".model.tmp.zip"
    model.save(tmp)
    tmp.replace(out / "model.zip")
    venv.close()
    eval_env.close()
    trained = int(model.num_timesteps)
    result = {
        "slug": spec.slug,
        "steps": trained,
        "wall_s": round(wall, 2),
        "steps_per_s": round((trained - start_steps) / max(time.perf_counter() - t0, 1e-9), 2),
        "resumed_from": start_steps,
        "n_envs": n,
        "health": health_summary(out),
    }
    write_json_atomic(out / "train.json", result)
    return result
