"""Training one run: ``visreward train`` (see :class:`~visreward.agents.spec.RunSpec`).

A run folder holds::

    config.json        spec, hyperparameters, command, package versions, git commit
    tb/                TensorBoard logs
    curve.csv          learning curve: oracle success rate of a short evaluation per interval
    health.csv         visual runs: visual-vs-oracle success decisions per interval
    checkpoints/       the last two checkpoint units, step-<N>/ (model.zip,
                       replay_buffer.pkl, state.json), for --resume; see agents.checkpoints
    model.zip          the final model
    classifier.pt      refining runs: the final classifier version (classifiers/: each one,
                       classifiers/step-<N>.pt; queries/: the frames a query run asked about)
    .lock              held while a process trains the run (one writer per run folder)
    train.json         written last: wall time, steps/s, reward-health summary, time to
                       skill (step and wall time of the first curve point at 80% success)
"""

from __future__ import annotations

import csv
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from visreward.agents.algos import build_model, check_hyperparams, model_class
from visreward.agents.callbacks import (
    Checkpoint,
    CurveHook,
    LearningCurve,
    RewardHealth,
    time_to_skill,
    truncate_csv,
)
from visreward.agents.checkpoints import CheckpointRef, load_latest, save_checkpoint
from visreward.agents.demo_buffer import (
    DEFAULT_DEMO_KINDS,
    DemoScorer,
    DemoTransitions,
    attach_demos,
    buffer_kwargs,
    demo_transitions,
    oracle_demo_rewards,
)
from visreward.agents.engines import get_engine
from visreward.agents.spec import (
    CURVE_SEED,
    FINAL_CLASSIFIER,
    RunSpec,
    env_factory,
    load_classifier,
    make_vec_env,
)
from visreward.classifiers.data import progress_targets
from visreward.errors import ConfigError
from visreward.io import atomic_path, ensure_dir, remove_leftovers, write_json_atomic
from visreward.locks import FolderLock
from visreward.provenance import provenance
from visreward.refine import OracleLabeller, RefinableClassifier, RefineSettings
from visreward.refine.callback import REFINE_FIELDS, DemoEmbeddings, Refiner
from visreward.rewards import get_reward
from visreward.rewards.base import FrameClassifier
from visreward.tasks import get_task


def same_spec(old: dict[str, Any], new: RunSpec) -> bool:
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


def _warn(msg: str) -> None:
    print(f"visreward: warning: {msg}", file=sys.stderr)


FALSE_SUCCESS_LIMIT = 0.25
"""Share of visual "success" decisions that the oracle calls failures, past which (with the
learned reward rising) a run is flagged as exploiting its classifier."""

FALSE_SUCCESS_MIN_FRAMES = 0.01
"""...provided those false successes are at least this share of the interval's frames: a
policy that never succeeds and passes a false "success" 7 times in 5000 frames (every one
of its visual successes false, so a share of 100%) is not seeking that state."""


PROGRESS_RHO_MIN = 0.2
"""A run rewarded by the progress head is flagged when, with the learned reward rising, the
median over its intervals of the head's rank correlation with -measure on the visited
states is below this (the head does not rank nearer states higher where the policy goes).
The median, not the last interval: on Fetch the exploited run's rho was 0.027 / 0.155 /
0.069 / 0.261 per 5k steps, while its head's mean on visited frames rose from 0.05 to
0.13 with the policy ending 0.38 m from the goal (README, "Refining the progress head")."""


def health_summary(run_dir: Path) -> dict[str, Any]:
    """Agreement with the oracle overall, and an exploitation flag.

    A run is flagged when its learned (visual) reward rose while either (a) the oracle
    success rate fell by more than 0.2 after its peak, or (b) in the last interval more than
    ``FALSE_SUCCESS_LIMIT`` of the states the visual reward called successes were oracle
    failures and those were at least ``FALSE_SUCCESS_MIN_FRAMES`` of the interval's frames
    (the policy found states the classifier wrongly rewards, and keeps visiting them), or
    (c) the reward reads the progress head and the median of its intervals'
    ``progress_rho`` is below ``PROGRESS_RHO_MIN``.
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
        frames = called + int(last["fn"]) + int(last["tn"])
        false_frames = int(last["fp"]) / frames if frames else 0.0
        out["last_false_success_share"] = round(false_share, 4)
        out["last_false_success_frames"] = round(false_frames, 4)
        if (rising and false_share > FALSE_SUCCESS_LIMIT
                and false_frames >= FALSE_SUCCESS_MIN_FRAMES):
            reasons.append(f"{false_share:.0%} of the visual successes in the last interval "
                           f"were oracle failures")
        rhos = [float(r["progress_rho"]) for r in rows if r.get("progress_rho")]
        rhos = [x for x in rhos if x == x]  # nan: an interval with a constant head
        if rhos:
            rho = float(np.median(rhos))
            out["median_progress_rho"] = round(rho, 4)
            if rising and rho < PROGRESS_RHO_MIN:
                reasons.append(f"the progress head's rank correlation with -measure on the "
                               f"visited states was {rho:.2f} (median over the intervals; "
                               f"< {PROGRESS_RHO_MIN})")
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
    lock_wait: float = 0,
    demos: str | None = None,
    on_curve: CurveHook | None = None,
) -> dict[str, Any]:
    """Train ``spec`` into folder ``out``; with ``resume``, continue from its newest sound
    checkpoint (or from its final model, when ``spec.steps`` grew past a finished run).

    One process at a time trains a run folder: a second one is refused (after waiting up
    to ``lock_wait`` seconds) with an error naming the first. ``demos``: a refining run's
    demonstrations where ``spec.demos`` names none (a study's own; not part of the run's
    identity). ``on_curve``: called with each learning-curve row; when it returns False the
    training stops there, and ``train.json`` says ``stopped_early`` (a pruned tuning trial).
    """
    out = Path(out)
    get_task(spec.task, threshold=spec.threshold)
    params = spec.hyperparams()
    engine = get_engine(spec.engine)
    if torch_threads:
        engine.set_threads(torch_threads)  # before the engine's first import (XLA's flags)
    check_hyperparams(spec.algo, params, spec.engine)
    if torch_threads:
        torch.set_num_threads(torch_threads)
    # fail early on a bad checkpoint, before the run folder is made; its engine is built
    # here, with the threads just set, so that the ONNX export is not timed as training
    classifier = load_classifier(spec)
    refining = None
    if spec.refine != "off":  # the demonstrations too, before any file is written
        assert classifier is not None
        refining = prepare_refinement(spec, classifier, demos)
        classifier = refining.clf
    if params.get("bc_weight") and not spec.demo_ratio:
        raise ConfigError("bc_weight clones the demonstration rows of each batch: it needs "
                          "demo_ratio > 0 (--demo-ratio R)")
    learner_demos = prepare_learner_demos(spec, classifier, demos) if spec.demo_ratio else None
    ensure_dir(out, "run folder")
    with FolderLock(out, "run folder", wait=lock_wait):
        return _train_locked(spec, out, params, classifier, resume, n_envs, verbose, command,
                             refining, on_curve, learner_demos)


def demos_path(spec: RunSpec, classifier: FrameClassifier | None, demos: str | None,
               purpose: str) -> str:
    """The demonstrations a run reads for ``purpose``: ``spec.demos``, else ``demos`` (a
    study's own), else the training data recorded in the classifier; one clear error when
    none is given or the file is not readable."""
    recorded = getattr(classifier, "metadata", {}).get("train_data") if classifier else None
    path = spec.demos or demos or recorded
    if not path:
        whose = (f"{spec.classifier!r} records no training data path" if spec.classifier
                 else f"reward {spec.reward!r} has no classifier to take them from")
        raise ConfigError(f"{purpose} needs demonstrations: pass --demos PATH ({whose})")
    if not Path(path).is_file():
        where = ("given with --demos" if spec.demos or demos
                 else f"recorded in {spec.classifier!r}")
        raise ConfigError(f"{purpose} needs demonstrations: {str(path)!r} ({where}) is not "
                          f"a readable file; pass --demos PATH")
    return str(path)


def _load_task_demos(path: str, task_name: str) -> Any:
    from visreward.demos.dataset import load_dataset

    ds = load_dataset(path)
    if ds.task_name != task_name:
        raise ConfigError(f"--demos {path!r} holds task {ds.task_name!r}, not {task_name!r}")
    return ds


@dataclass
class LearnerDemos:
    """A demonstration run's transitions and where they came from (made before its folder
    is); ``scorer`` rescores their frames with the live classifier (visual rewards)."""

    transitions: DemoTransitions
    rewards: np.ndarray
    scorer: DemoScorer | None
    path: str
    sha256: str
    kinds: tuple[str, ...]

    def record(self) -> dict[str, Any]:
        return {"demos": self.path, "demos_sha256": self.sha256, "kinds": list(self.kinds),
                "episodes": self.transitions.episodes, "transitions": len(self.transitions),
                "first_step_dropped": self.transitions.dropped_first}


def prepare_learner_demos(spec: RunSpec, classifier: FrameClassifier | None = None,
                          demos: str | None = None) -> LearnerDemos:
    """Load and check a ``demo_ratio`` run's demonstrations and score them with the run's
    reward (a visual reward through the classifier, never an oracle field)."""
    path = demos_path(spec, classifier, demos, f"demo_ratio {spec.demo_ratio}")
    task = get_task(spec.task, threshold=spec.threshold)
    ds = _load_task_demos(path, task.name)
    kinds = tuple(spec.demo_kinds or DEFAULT_DEMO_KINDS)
    tr = demo_transitions(ds, kinds)
    if tr.dropped_first:
        _warn(f"{tr.dropped_first} demonstration episode(s) in {path!r} were recorded before "
              f"the reset observation was stored: their first step is left out")
    reward = get_reward(spec.reward)
    scale = float(spec.hyperparams().get("reward_scale", 1))
    scorer = None
    if reward.visual:
        assert classifier is not None
        scorer = DemoScorer(tr.frames, reward, classifier, scale)
        rewards = scorer.rewards()
    else:
        rewards = oracle_demo_rewards(tr, reward, task) * scale
    return LearnerDemos(tr, rewards, scorer, path, ds.fingerprint(), kinds)


@dataclass
class Refining:
    """What a refining run needs, made before its folder is: the live classifier, the
    demonstrations' embeddings and where the demonstrations came from."""

    clf: RefinableClassifier
    demos: DemoEmbeddings
    demos_path: str
    demos_sha256: str


def prepare_refinement(spec: RunSpec, classifier: FrameClassifier,
                       demos: str | None = None) -> Refining:
    """Load the demonstrations a refining run takes its positives from (``spec.demos``, else
    ``demos``, else the path recorded in the classifier), check them, embed their frames."""
    from visreward.classifiers import SuccessClassifier

    assert isinstance(classifier, SuccessClassifier)
    path = demos_path(spec, classifier, demos, f"refine {spec.refine!r}")
    ds = _load_task_demos(path, get_task(spec.task).name)
    fs = ds.frame_set()
    if not fs.success.any():
        raise ConfigError(f"--demos {str(path)!r} has no success frame: refinement takes its "
                          f"positives from them")
    sha = ds.fingerprint()
    if classifier.metadata.get("data_sha256") and sha != classifier.metadata["data_sha256"]:
        _warn(f"the demonstrations {str(path)!r} are not the ones {spec.classifier!r} was "
              f"trained on (their fingerprints differ)")
    settings = RefineSettings.from_options(spec.refine_options)
    head = get_reward(spec.reward).head
    progress = None
    if head == "progress":  # the targets the progress head was trained on
        progress = progress_targets(fs, classifier.progress_target)
    clf = RefinableClassifier(classifier, settings, head=head).warm_up()
    return Refining(clf, DemoEmbeddings.of(clf, fs.frames, fs.success, progress), str(path),
                    sha)


def _check_folder(spec: RunSpec, out: Path, resume: bool) -> dict[str, Any] | None:
    """Refuse a folder that holds another run; the finished result when ``out`` already
    holds ``spec`` trained to its budget (e.g. a kill during the evaluation after it)."""
    if not (out / "config.json").exists():
        return None
    old = json.loads((out / "config.json").read_text())["spec"]
    ckpt = out / "checkpoints"
    if not resume:
        if (out / "train.json").exists() or ckpt.exists():
            raise ConfigError(
                f"run folder {str(out)!r} already holds a run; pass --resume "
                f"to continue it or choose another --out"
            )
    elif not same_spec(old, spec):
        raise ConfigError(
            f"run folder {str(out)!r} holds another run ({old}); "
            f"cannot resume it as {spec.to_dict()}"
        )
    done = out / "train.json"
    if resume and done.exists() and (out / "model.zip").exists():
        finished = json.loads(done.read_text())
        if int(finished["steps"]) >= spec.steps:
            return dict(finished)
    return None


def _train_locked(
    spec: RunSpec,
    out: Path,
    params: dict[str, Any],
    classifier: FrameClassifier | None,
    resume: bool,
    n_envs: int | None,
    verbose: int,
    command: list[str] | None,
    refining: Refining | None = None,
    on_curve: CurveHook | None = None,
    learner_demos: LearnerDemos | None = None,
) -> dict[str, Any]:
    task = get_task(spec.task, threshold=spec.threshold)
    finished = _check_folder(spec, out, resume)
    if finished is not None:
        return finished
    ckpt = out / "checkpoints"
    if resume:  # what a kill mid-write left (the folder is locked: no writer is in flight)
        for p in remove_leftovers(out):
            _warn(f"removed {p}, left half-written by an interrupted run")
    record: dict[str, Any] = {}
    if refining is not None:
        record["refine"] = {"demos": refining.demos_path, "demos_sha256": refining.demos_sha256,
                            "settings": refining.clf.settings.to_dict()}
    if learner_demos is not None:
        record["learner_demos"] = learner_demos.record()
    write_json_atomic(
        out / "config.json",
        {
            "spec": spec.to_dict(),
            "hyperparams": params,
            "command": command or sys.argv,
            **record,
            **provenance(),
        },
    )

    n = int(n_envs or params.get("n_envs", 1))
    reward_scale = float(params.get("reward_scale", 1))
    # subproc: each env steps and renders in its own process (the classifier stays here)
    venv = make_vec_env(spec, n, classifier, subprocess=params.get("vec_env") == "subproc",
                        reward_scale=reward_scale)
    cls = model_class(spec.algo, spec.engine, params)

    refiner = None
    if refining is not None:
        rounds = max(1, spec.steps // spec.refine_every)
        refiner = Refiner(refining.clf, spec.refine, spec.refine_every, refining.demos,
                          get_reward(spec.reward), out, labeller=OracleLabeller(),
                          queries=spec.queries if spec.refine == "query" else 0,
                          rounds_planned=rounds, seed=spec.seed, log=_warn,
                          reward_scale=reward_scale)
        scorer = None if learner_demos is None else learner_demos.scorer
        if scorer is not None:  # the demonstrations' rewards follow the refined classifier
            def rescore() -> None:
                rb: Any = refiner.model.replay_buffer  # type: ignore[attr-defined]
                rb.set_demo_rewards(scorer.rewards())

            refiner.after_round = rescore

    def load(ref: CheckpointRef) -> Any:
        m = cls.load(ref.model, env=venv, device="cpu")
        if isinstance(m, OffPolicyAlgorithm) and ref.buffer.exists():
            m.load_replay_buffer(ref.buffer)
        if learner_demos is not None and not getattr(m.replay_buffer, "demo_size", 0):
            raise ValueError("its replay buffer holds no demonstration transitions")
        if refiner is not None:  # its classifier version and stored embeddings
            if not (ref.path / "refine_state.npz").exists():
                raise ValueError("it lacks the refinement's state (refine_state.npz)")
            refiner.read_state(ref.path)
        return m

    loaded = load_latest(ckpt, load, log=_warn) if resume else None
    start_steps, prior_wall = 0, 0.0
    if loaded is not None:
        model, state = loaded
        start_steps = int(model.num_timesteps)
        prior_wall = float(state.get("wall_s", 0.0))
        for name in ("curve.csv", "health.csv"):
            truncate_csv(out / name, start_steps)
    else:
        model = build_model(
            spec.algo, venv, params, spec.seed, str(out / "tb"), verbose, spec.engine,
            extra=None if learner_demos is None else buffer_kwargs(spec.demo_ratio),
        )
        if learner_demos is not None:
            attach_demos(model, learner_demos.transitions, learner_demos.rewards)
        for name in ("curve.csv", "health.csv"):
            (out / name).unlink(missing_ok=True)

    eval_env = env_factory(spec, render=False)()
    seeds = [CURVE_SEED + i for i in range(spec.eval_episodes)]
    curve = LearningCurve(out / "curve.csv", eval_env, task, spec.eval_every, seeds, prior_wall,
                          on_record=on_curve)
    t0 = time.perf_counter()

    def extra() -> dict[str, Any]:
        return {"wall_s": round(prior_wall + time.perf_counter() - t0, 2)}

    write_files = None if refiner is None else refiner.write_state
    callbacks: list[Any] = [curve, Checkpoint(ckpt, spec.checkpoint_every, extra, write_files)]
    if refiner is not None:
        callbacks.insert(0, refiner)  # stores each step's embedding before anything else
    if get_reward(spec.reward).visual:
        assert classifier is not None
        fields: tuple[str, ...] = () if refiner is None else REFINE_FIELDS
        health_extra = (None if refiner is None else
                        (lambda: {k: refiner.stats[k] for k in REFINE_FIELDS}))
        callbacks.append(
            RewardHealth(out / "health.csv", spec.eval_every, threshold=classifier.threshold,
                         extra=health_extra, extra_fields=fields,
                         progress=get_reward(spec.reward).head == "progress")
        )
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
    if curve.last_step != model.num_timesteps and remaining > 0 and not curve.stopped:
        curve.num_timesteps = model.num_timesteps
        curve.record()  # the curve always ends at the final step
    save_checkpoint(model, ckpt, {"wall_s": round(wall, 2)}, write_files)
    if refiner is not None:  # the final version: evaluate and the report use it
        refiner.clf.snapshot(refiner.clf.step, {"mode": spec.refine}).save(
            out / FINAL_CLASSIFIER)
    with atomic_path(out / "model.zip") as tmp:
        model.save(tmp)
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
        "torch_threads": torch.get_num_threads(),
        "health": health_summary(out),
        "time_to_skill": time_to_skill(out / "curve.csv"),
    }
    if curve.stopped:
        result["stopped_early"] = True
    if refiner is not None:
        result["refine"] = {**refiner.stats, "mode": spec.refine,
                            "collapsed": bool(refiner.stats["collapsed_at"])}
    write_json_atomic(out / "train.json", result)
    return result
