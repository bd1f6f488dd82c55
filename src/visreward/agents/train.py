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
    bc_pretrain.json   runs whose actor is cloned first: the cloning's losses and seconds
    critic_pretrain.json  runs whose critic is fitted to the demonstrations first: the same
    train.json         written last: wall time, steps/s, reward-health summary, time to
                       skill (agents.callbacks.time_to_skill: step and wall time from which
                       the curve holds 80% success; the first point at 80% beside it)

The learning curve's first point is at step 0, before any RL step and after any cloning of
the actor: the success of what the run starts from. A ``bc-only`` control (RunSpec.control)
stops there.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from visreward.agents.algos import build_model, check_hyperparams, model_class
from visreward.agents.callbacks import (
    PROGRESS_FILE,
    Checkpoint,
    CurveHook,
    LearningCurve,
    RewardHealth,
    RunProgress,
    first_point_at,
    time_to_skill,
    truncate_csv,
)
from visreward.agents.checkpoints import (
    CheckpointRef,
    load_buffer,
    load_latest,
    save_checkpoint,
)
from visreward.agents.demo_buffer import attach_demos, buffer_kwargs, check_demo_batch
from visreward.agents.demo_starts import check_starts, start_settings
from visreward.agents.engines import get_engine
from visreward.agents.health import health_summary
from visreward.agents.inputs import (
    LearnerDemos,
    RefinementSetup,
    prepare_learner_demos,
    prepare_refinement,
)
from visreward.agents.interventions import Intervener, scripted_interveners
from visreward.agents.spec import (
    CURVE_SEED,
    FINAL_CLASSIFIER,
    RunSpec,
    StartDraws,
    env_factory,
    load_classifier,
    make_vec_env,
)
from visreward.devices import torch_device
from visreward.errors import CheckpointMismatch, ConfigError, warn
from visreward.io import (
    atomic_path,
    ensure_dir,
    file_sha256,
    read_json,
    remove_leftovers,
    write_json_atomic,
)
from visreward.locks import FolderLock
from visreward.provenance import provenance
from visreward.refine import OracleLabeller
from visreward.refine.callback import REFINE_FIELDS, RefinementCallback
from visreward.rewards import get_reward
from visreward.rewards.base import FrameClassifier
from visreward.tasks import get_task
from visreward.tasks.base import Task


def same_spec(old: dict[str, Any], new: RunSpec) -> bool:
    """Whether a stored spec (``config.json``) is ``new`` up to its step budget. Compared by
    :meth:`RunSpec.identity`, so a spec stored before a field was added (e.g. ``tag``) still
    matches while ``new`` holds that field's default; the classifier by
    :func:`same_classifier`, so a run in a moved study folder can go on."""
    try:
        stored = RunSpec.from_dict(dict(old)).identity()
    except TypeError:  # a field this version does not know
        return False
    want = new.identity()
    for d in (stored, want):
        d.pop("steps", None)
    return (same_classifier(stored.pop("classifier", None), want.pop("classifier", None))
            and stored == want)


def same_classifier(old: str | None, new: str | None) -> bool:
    """Whether a run's stored classifier path names the classifier at ``new``: the same
    file name (as the study store's digest names it) and, where both files exist as two
    files, the same bytes. A path that no longer exists (its folder moved) counts by name."""
    if not old or not new:
        return not old and not new
    po, pn = Path(old), Path(new)
    if po.name != pn.name:
        return False
    if po.exists() and pn.exists() and po.resolve() != pn.resolve():
        return file_sha256(po) == file_sha256(pn)
    return True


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
    interveners: Sequence[Intervener] | None = None,
    clone_cache: Path | None = None,
) -> dict[str, Any]:
    """Train ``spec`` into folder ``out``; with ``resume``, continue from its newest sound
    checkpoint (or from its final model, when ``spec.steps`` grew past a finished run).

    One process at a time trains a run folder: a second one is refused (after waiting up
    to ``lock_wait`` seconds) with an error naming the first. ``demos``: a refining run's
    demonstrations where ``spec.demos`` names none (a study's own; not part of the run's
    identity). ``on_curve``: called with each learning-curve row; when it returns False the
    training stops there, and ``train.json`` says ``stopped_early`` (a pruned tuning trial).
    ``interveners``: one per env, who may take over its episodes (a person's, see
    :mod:`visreward.agents.interventions`); by default the scripted expert of the
    ``intervene_*`` keys, if any. ``clone_cache``: a folder where the actor cloned by
    ``bc_pretrain_steps`` is stored and found again by the runs that would clone it
    identically (:mod:`visreward.agents.clone_cache`; a study's runs share one).
    """
    out = Path(out)
    task = get_task(spec.task, threshold=spec.threshold)
    params = spec.hyperparams()
    engine = get_engine(spec.engine)
    if torch_threads:
        engine.set_threads(torch_threads)  # before the engine's first import (XLA's flags)
    check_hyperparams(spec.algo, params, spec.engine)
    start_share, _, _ = start_settings(params, task)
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
    _check_needs_demos(spec, params, interveners)
    _check_control_recipe(spec, params, interveners)
    check_demo_batch(spec.batch_demo_ratio, int(params.get("batch_size", 256)))
    learner_demos = prepare_learner_demos(spec, classifier, demos) if spec.demo_ratio else None
    if start_share:
        assert learner_demos is not None
        check_starts(task, learner_demos.starts)
    ensure_dir(out, "run folder")
    with FolderLock(out, "run folder", wait=lock_wait):
        return _train_locked(spec, out, params, classifier, resume, n_envs, verbose, command,
                             refining, on_curve, learner_demos, interveners, clone_cache)


def _check_needs_demos(spec: RunSpec, params: dict[str, Any],
                       interveners: Sequence[Intervener] | None) -> None:
    """The keys that act on the demonstration buffer need one (``demo_ratio`` > 0)."""
    if spec.demo_ratio:
        return
    used = [k for k in ("bc_weight", "bc_pretrain_steps", "critic_pretrain_steps",
                        "intervene_episodes", "demo_start_share") if params.get(k)]
    if interveners is not None:
        used.append("an intervener")
    if used:
        raise ConfigError(f"{', '.join(used)}: acts on the demonstration buffer, so the run "
                          f"needs demo_ratio > 0 (--demo-ratio R)")


def _check_control_recipe(spec: RunSpec, params: dict[str, Any],
                          interveners: Sequence[Intervener] | None) -> None:
    """A ``bc-only`` control needs a cloned actor to evaluate; no control takes
    interventions (they would add demonstration rows to a batch that has none)."""
    if spec.control == "bc-only" and not params.get("bc_pretrain_steps"):
        raise ConfigError(f"control 'bc-only' evaluates the cloned actor, but the recipe of "
                          f"{spec.algo} on {spec.task} ({spec.engine}) clones none: set "
                          f"bc_pretrain_steps > 0")
    if spec.control and (params.get("intervene_episodes") or interveners is not None):
        raise ConfigError(f"control {spec.control!r} takes no interventions "
                          f"(intervene_episodes, an intervener)")


def _demo_starts(spec: RunSpec, params: dict[str, Any], task: Task,
                 learner_demos: LearnerDemos | None, n: int) -> list[StartDraws] | None:
    """Each env's demonstration starts (``demo_start_*``), or ``None`` when off."""
    share, latest, fade = start_settings(params, task)
    if not share:
        return None
    assert learner_demos is not None
    return [(learner_demos.starts, share, latest, [spec.seed, i, 1], fade) for i in range(n)]


def _check_folder(spec: RunSpec, out: Path, resume: bool) -> dict[str, Any] | None:
    """Refuse a folder that holds another run; the finished result when ``out`` already
    holds ``spec`` trained to its budget (e.g. a kill during the evaluation after it)."""
    if not (out / "config.json").exists():
        return None
    old = read_json(out / "config.json")["spec"]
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
        finished = read_json(done)
        if int(finished["steps"]) >= spec.steps:
            return dict(finished)
    return None


def _write_config(out: Path, spec: RunSpec, params: dict[str, Any], command: list[str] | None,
                  refining: RefinementSetup | None, learner_demos: LearnerDemos | None) -> None:
    """``config.json``: the spec, the resolved hyperparameters, the command, what the run
    read (refinement and learner demonstrations) and the provenance."""
    record: dict[str, Any] = {}
    if refining is not None:
        record["refine"] = {"demos": refining.demos_path, "demos_sha256": refining.demos_sha256,
                            "settings": refining.clf.settings.to_dict()}
    if learner_demos is not None:
        record["learner_demos"] = learner_demos.record()
    write_json_atomic(out / "config.json", {"spec": spec.to_dict(), "hyperparams": params,
                                            "command": command or sys.argv, **record,
                                            **provenance()})


def _refinement_callback(spec: RunSpec, refining: RefinementSetup | None, out: Path,
                         reward_scale: float,
                         learner_demos: LearnerDemos | None) -> RefinementCallback | None:
    """The callback that refines the classifier between rounds; a demonstration run's
    demonstration rewards follow each refined version."""
    if refining is None:
        return None
    rounds = max(1, spec.steps // spec.refine_every)
    refiner = RefinementCallback(refining.clf, spec.refine, spec.refine_every, refining.demos,
                                 get_reward(spec.reward), out, labeller=OracleLabeller(),
                                 queries=spec.queries if spec.refine == "query" else 0,
                                 rounds_planned=rounds, seed=spec.seed, log=warn,
                                 reward_scale=reward_scale)
    scorer = None if learner_demos is None else learner_demos.scorer
    if scorer is not None:
        def rescore() -> None:
            rb: Any = refiner.model.replay_buffer  # type: ignore[attr-defined]
            rb.set_demo_rewards(scorer.rewards())

        refiner.after_round = rescore
    return refiner


def _model(spec: RunSpec, out: Path, params: dict[str, Any], venv: Any, resume: bool,
           verbose: int, refiner: RefinementCallback | None,
           learner_demos: LearnerDemos | None,
           clone_cache: Path | None = None) -> tuple[Any, int, float]:
    """``(model, start_steps, prior_wall_s)``: resumed from the newest sound checkpoint
    (its curve and health rows past it dropped), else built afresh (``prior_wall_s``: the
    seconds its actor's behaviour cloning and its critic's fit took, if any)."""
    cls = model_class(spec.algo, spec.engine, params)

    def load(ref: CheckpointRef) -> Any:
        m = cls.load(ref.model, env=venv, device=torch_device())
        if isinstance(m, OffPolicyAlgorithm) and ref.buffer.exists():
            load_buffer(m, ref.buffer)
        if learner_demos is not None and not getattr(m.replay_buffer, "demo_size", 0):
            raise CheckpointMismatch("its replay buffer holds no demonstration transitions")
        if refiner is not None:  # its classifier version and stored embeddings
            if not (ref.path / "refine_state.npz").exists():
                raise CheckpointMismatch("it lacks the refinement's state (refine_state.npz)")
            refiner.read_state(ref.path)
        return m

    loaded = load_latest(out / "checkpoints", load, log=warn) if resume else None
    if loaded is not None:
        model, state = loaded
        start_steps = int(model.num_timesteps)
        for name in ("curve.csv", "health.csv"):
            truncate_csv(out / name, start_steps)
        return model, start_steps, float(state.get("wall_s", 0.0))
    model = build_model(
        spec.algo, venv, params, spec.seed, str(out / "tb"), verbose, spec.engine,
        extra=None if learner_demos is None else buffer_kwargs(spec.batch_demo_ratio),
    )
    if learner_demos is not None:
        attach_demos(model, learner_demos.transitions, learner_demos.rewards)
    cloned_s = 0.0  # the cloning (and fit) is part of the run's wall time and time to skill
    if params.get("bc_pretrain_steps"):
        from visreward.agents.clone_cache import cached_clone

        stats = cached_clone(model, int(params["bc_pretrain_steps"]), spec.seed, clone_cache)
        cloned_s = float(stats["wall_s"])
        write_json_atomic(out / "bc_pretrain.json", stats)
    if params.get("critic_pretrain_steps"):
        from visreward.agents.bc import pretrain_critic

        t0 = time.perf_counter()
        stats = pretrain_critic(model, int(params["critic_pretrain_steps"]), spec.seed)
        fitted_s = time.perf_counter() - t0
        cloned_s += fitted_s
        write_json_atomic(out / "critic_pretrain.json", {**stats, "wall_s": round(fitted_s, 2)})
    for name in ("curve.csv", "health.csv"):
        (out / name).unlink(missing_ok=True)
    return model, 0, cloned_s


def _health_callback(spec: RunSpec, out: Path, classifier: FrameClassifier | None,
                     refiner: RefinementCallback | None) -> RewardHealth | None:
    """A visual run's visual-vs-oracle decisions per interval (``health.csv``)."""
    if not get_reward(spec.reward).visual:
        return None
    assert classifier is not None
    fields: tuple[str, ...] = () if refiner is None else REFINE_FIELDS
    extra = None if refiner is None else (lambda: {k: refiner.stats[k] for k in REFINE_FIELDS})
    return RewardHealth(out / "health.csv", spec.eval_every, threshold=classifier.threshold,
                        extra=extra, extra_fields=fields,
                        progress=get_reward(spec.reward).head == "progress")


def _train_locked(
    spec: RunSpec,
    out: Path,
    params: dict[str, Any],
    classifier: FrameClassifier | None,
    resume: bool,
    n_envs: int | None,
    verbose: int,
    command: list[str] | None,
    refining: RefinementSetup | None = None,
    on_curve: CurveHook | None = None,
    learner_demos: LearnerDemos | None = None,
    interveners: Sequence[Intervener] | None = None,
    clone_cache: Path | None = None,
) -> dict[str, Any]:
    task = get_task(spec.task, threshold=spec.threshold)
    finished = _check_folder(spec, out, resume)
    if finished is not None:
        return finished
    if resume:  # what a kill mid-write left (the folder is locked: no writer is in flight)
        for p in remove_leftovers(out):
            warn(f"removed {p}, left half-written by an interrupted run")
    _write_config(out, spec, params, command, refining, learner_demos)
    n = int(n_envs or params.get("n_envs", 1))
    reward_scale = float(params.get("reward_scale", 1))
    # subproc: each env steps and renders in its own process (the classifier stays here)
    if interveners is None:
        interveners = scripted_interveners(task, params, spec.seed, n)
    starts = _demo_starts(spec, params, task, learner_demos, n)
    venv = make_vec_env(spec, n, classifier, subprocess=params.get("vec_env") == "subproc",
                        reward_scale=reward_scale, interveners=interveners, starts=starts)
    refiner = _refinement_callback(spec, refining, out, reward_scale, learner_demos)
    model, start_steps, prior_wall = _model(spec, out, params, venv, resume, verbose, refiner,
                                            learner_demos, clone_cache)
    if interveners is not None:  # a resumed run's interventions go on where they were
        venv.env_method("skip_episodes", start_steps // (n * task.episode_steps))
    if starts is not None:
        venv.env_method("skip_start_draws", start_steps // (n * task.episode_steps))
    eval_env = env_factory(spec, render=False)()
    seeds = [CURVE_SEED + i for i in range(spec.eval_episodes)]
    t0 = time.perf_counter()
    # an off-policy model trains once more after its last step: that point waits for it
    final_step = spec.steps if isinstance(model, OffPolicyAlgorithm) else None
    curve = LearningCurve(out / "curve.csv", eval_env, task, spec.eval_every, seeds, prior_wall,
                          on_record=on_curve, final_step=final_step)
    if start_steps == 0:  # what the run starts from (after any cloning): step 0
        curve.init_callback(model)
        curve.record()

    def extra() -> dict[str, Any]:
        return {"wall_s": round(prior_wall + time.perf_counter() - t0, 2)}

    write_files = None if refiner is None else refiner.write_state
    checkpoint = Checkpoint(out / "checkpoints", spec.checkpoint_every, extra, write_files)
    callbacks = _callbacks(spec, out, classifier, refiner, curve, checkpoint)
    remaining = spec.steps - start_steps
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callbacks,
                    reset_num_timesteps=start_steps == 0, tb_log_name="run",
                    progress_bar=verbose > 0)
    wall = prior_wall + time.perf_counter() - t0
    if curve.last_step != model.num_timesteps and remaining > 0 and not curve.stopped:
        curve.num_timesteps = model.num_timesteps
        # the curve always ends at the final step, with the final model; a point that was
        # due there goes to on_curve too, as every due point does
        if curve.held:
            curve.point()
        else:
            curve.record()
    _save_final(spec, out, model, wall, refiner)
    venv.close()
    eval_env.close()
    return _finish(spec, out, model, start_steps, wall, time.perf_counter() - t0, n, curve,
                   refiner)


def _save_final(spec: RunSpec, out: Path, model: Any, wall: float,
                refiner: RefinementCallback | None) -> None:
    """The last checkpoint, a refining run's final classifier (evaluate and the report use
    it) and ``model.zip``."""
    write_files = None if refiner is None else refiner.write_state
    save_checkpoint(model, out / "checkpoints", {"wall_s": round(wall, 2)}, write_files)
    if refiner is not None:
        refiner.clf.snapshot(refiner.clf.step, {"mode": spec.refine}).save(
            out / FINAL_CLASSIFIER)
    with atomic_path(out / "model.zip") as tmp:
        model.save(tmp)


def _callbacks(spec: RunSpec, out: Path, classifier: FrameClassifier | None,
               refiner: RefinementCallback | None, curve: LearningCurve,
               checkpoint: Checkpoint) -> CallbackList:
    """The refiner (first: it stores each step's embedding before anything else reads
    it), the learning curve, the checkpoints, how far the run is (every 1% of its steps,
    at least 100) and a visual run's reward health."""
    progress = RunProgress(out / PROGRESS_FILE, max(spec.steps // 100, 100), spec.steps,
                           spec.slug)
    callbacks: list[Any] = [curve, checkpoint, progress]
    if refiner is not None:
        callbacks.insert(0, refiner)
    health = _health_callback(spec, out, classifier, refiner)
    if health is not None:
        callbacks.append(health)
    return CallbackList(callbacks)


def _finish(spec: RunSpec, out: Path, model: Any, start_steps: int, wall: float,
            session_s: float, n: int, curve: LearningCurve,
            refiner: RefinementCallback | None) -> dict[str, Any]:
    """``train.json``, written last: wall time, steps/s, health, time to skill."""
    trained = int(model.num_timesteps)
    result = {
        "slug": spec.slug,
        "steps": trained,
        "wall_s": round(wall, 2),
        "steps_per_s": round((trained - start_steps) / max(session_s, 1e-9), 2),
        "resumed_from": start_steps,
        "n_envs": n,
        "torch_threads": torch.get_num_threads(),
        "health": health_summary(out, spec.eval_episodes),
        "time_to_skill": time_to_skill(out / "curve.csv"),
        "first_point_at_skill": first_point_at(out / "curve.csv"),
    }
    if curve.stopped:
        result["stopped_early"] = True
    rb: Any = getattr(model, "replay_buffer", None)
    if getattr(rb, "demo_size", 0) > getattr(rb, "demo_recorded", 0):
        result["intervention_transitions"] = rb.demo_size - rb.demo_recorded
    if refiner is not None:
        result["refine"] = {**refiner.stats, "mode": spec.refine,
                            "collapsed": bool(refiner.stats["collapsed_at"])}
    write_json_atomic(out / "train.json", result)
    return result
