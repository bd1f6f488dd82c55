"""``visreward tune``: an Optuna study of one task x algorithm x reward's hyperparameters.

A tuning folder holds::

    tune.db         the Optuna study (SQLite): every trial, its parameters, curve points
                    and state; a killed tune resumes from it with no finished trial lost
    trials/         one run folder per trial, trial-<NNNN>/, made by the same code as
                    ``visreward train`` (config.json, curve.csv, model.zip, train.json)
    trials.csv      one row per trial: state, objective, success, final measure, parameters
    best.yaml       the best trial's hyperparameters as an entry of configs/hyperparams/
    importance.json Optuna's importance of each parameter (fANOVA, over complete trials)
    history.png     the objective of each trial and the best so far
    .lock           held while a tune runs in the folder

The objective of a trial is the oracle success rate of its learning curve's last
``last_points`` points, with the final oracle measure (distance, or |angle|) as the
tie-break: ``success + tie / (E * K + 1)`` where ``tie = 1 / (1 + final / threshold)`` lies
in (0, 1], E is the curve's episodes per point and K the points, so one more success always
outweighs any distance. Each curve point is reported to the pruner the same way (K = 1).
"""

from __future__ import annotations

import contextlib
import csv
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from visreward.agents.engines import DEFAULT_ENGINE
from visreward.agents.spec import RunSpec
from visreward.errors import ConfigError, WorkFailed
from visreward.io import ensure_dir
from visreward.locks import FolderLock
from visreward.provenance import provenance
from visreward.study.work import TrialItem, driver_plugins
from visreward.tasks import get_task
from visreward.tune.report import write_outputs
from visreward.tune.space import SearchSpace
from visreward.tune.storage import STUDY_NAME, optuna_module, storage_url

PRUNERS = ("median", "none", "threshold=X")


@dataclass(frozen=True)
class TuneConfig:
    """What one tuning searches, and how each trial is trained and scored.

    Attributes:
        task, algo, reward: registry names (as ``visreward train``).
        trials: trials in all (a resumed tune runs the ones still missing).
        steps: environment steps of each trial.
        engine: ``sb3`` or ``sbx``.
        seed: every trial's training seed (validate the winner on other seeds), and the
            sampler's base seed.
        eval_every, eval_episodes: the learning curve that scores and prunes a trial.
        last_points: curve points the objective averages.
        params: the search-space keys to tune (empty: all of the space).
        space: a search-space YAML replacing the packaged one (None: the packaged one).
        pruner: ``median`` (Optuna's MedianPruner), ``none``, or ``threshold=X`` (prune a
            trial whose curve point is below X once past the warm-up).
        prune_warmup: steps before which no trial is pruned (None: a third of ``steps``).
        startup_trials: trials sampled at random before TPE, and finished before the
            median pruner prunes.
        classifier, threshold: as ``visreward train`` (a visual reward's classifier).
        packaged_first: a new tuning's first trial is the packaged entry (its values of
            the space's keys; a key whose packaged value lies outside the space, or a
            network size the entry leaves to the library, is sampled), the reference every
            other trial is scored against on the same seed. Not part of the identity: it
            only shapes a new study.
    """

    task: str
    algo: str
    reward: str
    trials: int
    steps: int
    engine: str = DEFAULT_ENGINE
    seed: int = 0
    eval_every: int | None = None
    eval_episodes: int = 10
    last_points: int = 3
    params: tuple[str, ...] = ()
    space: str | None = None
    pruner: str = "median"
    prune_warmup: int | None = None
    startup_trials: int = 5
    classifier: str | None = None
    threshold: float | None = None
    packaged_first: bool = True
    _space: SearchSpace | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.trials, int) or isinstance(self.trials, bool) or self.trials < 1:
            raise ConfigError(f"trials must be an integer >= 1, got {self.trials!r}")
        if not isinstance(self.last_points, int) or self.last_points < 1:
            raise ConfigError(f"last_points must be an integer >= 1, got {self.last_points!r}")
        if not isinstance(self.startup_trials, int) or self.startup_trials < 0:
            raise ConfigError(f"startup_trials must be an integer >= 0, "
                              f"got {self.startup_trials!r}")
        pruner_threshold(self.pruner)
        spec = self.spec({})  # task, algorithm, reward, engine, steps, classifier...
        if self.prune_warmup is not None and not 0 <= self.prune_warmup <= self.steps:
            raise ConfigError(f"prune_warmup must be in [0, steps={self.steps}], "
                              f"got {self.prune_warmup!r}")
        if spec.eval_every > self.steps:
            raise ConfigError(f"eval_every={spec.eval_every} is past steps={self.steps}: the "
                              f"curve that scores a trial would be empty")
        space = SearchSpace.load(self.algo, self.space, list(self.params), self.engine)
        object.__setattr__(self, "_space", space)

    @property
    def search_space(self) -> SearchSpace:
        assert self._space is not None
        return self._space

    @property
    def curve_every(self) -> int:
        return self.eval_every or max(1, self.steps // 10)

    @property
    def warmup(self) -> int:
        return self.steps // 3 if self.prune_warmup is None else self.prune_warmup

    def spec(self, overrides: dict[str, Any]) -> RunSpec:
        return RunSpec(task=self.task, algo=self.algo, reward=self.reward, seed=self.seed,
                       steps=self.steps, classifier=self.classifier, overrides=overrides,
                       eval_every=self.curve_every, eval_episodes=self.eval_episodes,
                       checkpoint_every=self.steps, threshold=self.threshold,
                       engine=self.engine)

    def identity(self) -> dict[str, Any]:
        """What the stored trials depend on (all but the number of trials)."""
        d = {k: v for k, v in asdict(self).items()
             if k not in ("trials", "_space", "packaged_first")}
        d["params"] = list(self.params)
        d["space_dims"] = [asdict(dim) for dim in self.search_space.dims]
        return _plain(d)


def _plain(obj: Any) -> Any:
    """Tuples as lists, so that a config compares equal after a JSON round trip."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def pruner_threshold(name: str) -> float | None:
    """The X of ``threshold=X`` (None for the other pruners); ConfigError if unknown."""
    if name in ("median", "none"):
        return None
    key, sep, value = name.partition("=")
    with contextlib.suppress(ValueError):
        if key == "threshold" and sep:
            return float(value)
    raise ConfigError(f"unknown pruner {name!r}; allowed: {', '.join(PRUNERS)}")


def _pruner(cfg: TuneConfig) -> Any:
    optuna = optuna_module()
    if cfg.pruner == "none":
        return optuna.pruners.NopPruner()
    x = pruner_threshold(cfg.pruner)
    if x is not None:
        return optuna.pruners.ThresholdPruner(lower=x, n_warmup_steps=cfg.warmup)
    return optuna.pruners.MedianPruner(n_startup_trials=cfg.startup_trials,
                                       n_warmup_steps=cfg.warmup)


def _load_study(cfg: TuneConfig, folder: Path, sampler_seed: int, create: bool = False) -> Any:
    optuna = optuna_module()
    sampler = optuna.samplers.TPESampler(seed=sampler_seed, n_startup_trials=cfg.startup_trials,
                                         constant_liar=True)
    storage = optuna.storages.RDBStorage(storage_url(folder),
                                         engine_kwargs={"connect_args": {"timeout": 60}})
    if create:
        return optuna.create_study(study_name=STUDY_NAME, storage=storage, sampler=sampler,
                                   pruner=_pruner(cfg), direction="maximize",
                                   load_if_exists=True)
    return optuna.load_study(study_name=STUDY_NAME, storage=storage, sampler=sampler,
                             pruner=_pruner(cfg))


def point_value(success: float, final: float, threshold: float, episodes: int) -> float:
    """Success with the final measure as a tie-break no larger than one episode's success."""
    tie = 1.0 / (1.0 + max(final, 0.0) / threshold)
    return float(success + tie / (episodes + 1))


def curve_score(rows: list[dict[str, str]], k: int, threshold: float,
                episodes: int) -> dict[str, float]:
    """The objective of a finished trial from its curve rows (the last ``k``)."""
    last = rows[-k:]
    success = sum(float(r["success_rate"]) for r in last) / len(last)
    final = sum(float(r["mean_final_measure"]) for r in last) / len(last)
    return {"value": point_value(success, final, threshold, episodes * len(last)),
            "success": success, "final_measure": final}


def trial_dir(folder: Path, number: int) -> Path:
    return folder / "trials" / f"trial-{number:04d}"


def run_trial(item: TrialItem) -> dict[str, Any]:
    """One trial, in a worker: ask the study for parameters, train a run folder with them
    (pruned by its curve), tell the study the outcome. Picklable for the backends."""
    item.start()  # the driver's plugins: a plugin task's trial needs them
    from visreward.agents.train import train_run

    optuna = optuna_module()
    cfg = TuneConfig(**item.config)
    folder = Path(item.folder)
    study = _load_study(cfg, folder, item.sampler_seed)
    trial = study.ask()
    space = cfg.search_space
    run_dir = trial_dir(folder, trial.number)
    t0 = time.perf_counter()
    try:
        values = space.sample(trial)  # first: a trial killed after its draws is retried
        task = get_task(cfg.task, threshold=cfg.threshold)
        spec = cfg.spec(space.overrides(cfg.task, values))
        trial.set_user_attr("run_dir", str(run_dir.relative_to(folder)))
        if run_dir.exists():  # left by a tune whose database is gone: kept aside
            run_dir.rename(run_dir.with_name(f"{run_dir.name}.old-{int(time.time())}"))

        def on_curve(row: dict[str, Any]) -> bool:
            v = point_value(row["success_rate"], row["mean_final_measure"], task.threshold,
                            cfg.eval_episodes)
            trial.report(v, int(row["step"]))
            return not trial.should_prune()

        result = train_run(spec, run_dir, torch_threads=item.threads, on_curve=on_curve,
                           command=item.argv)
        with (run_dir / "curve.csv").open() as f:
            rows = list(csv.DictReader(f))
        score = curve_score(rows, cfg.last_points, task.threshold, cfg.eval_episodes)
        for k in ("success", "final_measure"):
            trial.set_user_attr(k, score[k])
        trial.set_user_attr("steps", int(result["steps"]))
        trial.set_user_attr("steps_per_s", float(result["steps_per_s"]))
        trial.set_user_attr("wall_s", round(time.perf_counter() - t0, 1))
        if result.get("stopped_early"):
            study.tell(trial, state=optuna.trial.TrialState.PRUNED)
            state = "pruned"
        else:
            study.tell(trial, score["value"])
            state = "complete"
    except Exception as exc:  # a diverging or invalid combination: recorded, not fatal
        trial.set_user_attr("error", f"{type(exc).__name__}: {exc}")
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
        return {"number": trial.number, "state": "failed", "error": f"{exc}"}
    return {"number": trial.number, "state": state, **score,
            "wall_s": round(time.perf_counter() - t0, 1)}


def _open_tuning(cfg: TuneConfig, folder: Path, command: list[str] | None, log: Any) -> Any:
    """The folder's Optuna study: created and recorded (config, command, provenance; the
    packaged entry queued first) or, when it exists, refused unless it is this tuning."""
    study = _load_study(cfg, folder, cfg.seed, create=True)
    stored, ident = study.user_attrs.get("config"), cfg.identity()
    if stored is None:
        study.set_user_attr("config", ident)
        study.set_user_attr("command", command or sys.argv)
        study.set_user_attr("provenance", provenance())
        if cfg.packaged_first and not study.get_trials(deepcopy=False):
            first = cfg.search_space.packaged(cfg.task)
            study.enqueue_trial(first, user_attrs={"packaged": True})
            log(f"tune: trial 0 is the packaged entry ({', '.join(sorted(first))}"
                f"{'; the rest sampled' if len(first) < len(cfg.search_space.dims) else ''})")
    elif stored != ident:
        diff = sorted(k for k in set(stored) | set(ident) if stored.get(k) != ident.get(k))
        raise ConfigError(f"tuning folder {str(folder)!r} holds another tuning (it differs "
                          f"in {', '.join(diff)}); resume it with the same options or "
                          f"choose another --out")
    study.set_user_attr("trials", cfg.trials)
    return study


def tune(cfg: TuneConfig, out: str | Path, *, backend: str = "local", workers: int = 1,
         address: str | None = None, command: list[str] | None = None,
         log: Any = print) -> dict[str, Any]:
    """Run (or resume) the tuning ``cfg`` in folder ``out``; write its outputs; return the
    summary. Trials of a killed tune that were running are recorded as failed and their
    parameters tried again first."""
    from visreward.study.backends import make_backend, threads_per_worker

    optuna_module()
    folder = ensure_dir(out, "tuning folder")
    be = make_backend(backend, workers, address)
    with FolderLock(folder, "tuning folder"):
        study = _open_tuning(cfg, folder, command, log)
        _recover_killed(study, log)
        states = [t.state.name for t in study.get_trials(deepcopy=False)]
        done = sum(s in ("COMPLETE", "PRUNED") for s in states)
        todo = max(0, cfg.trials - done)
        log(f"tune: {cfg.algo} on {cfg.task} ({cfg.reward}, {cfg.steps} steps, engine "
            f"{cfg.engine}): {done} of {cfg.trials} trials done, {todo} to run on "
            f"{backend} x{workers}; folder {folder}")
        threads = threads_per_worker(workers) if backend == "local" else 1
        conf = {k: v for k, v in asdict(cfg).items() if k != "_space"}
        argv = None if command is None else tuple(command)
        plugins, plugin_path = driver_plugins()
        items = [TrialItem(config=conf, folder=str(folder), threads=threads,
                           sampler_seed=cfg.seed * 100_003 + len(states) + i, command=argv,
                           plugins=plugins, plugin_path=plugin_path) for i in range(todo)]
        finished = [done]
        errors: list[str] = []

        def on_event(kind: str, item: TrialItem, payload: Any) -> None:
            if kind == "done":
                finished[0] += payload["state"] != "failed"
                if payload["state"] == "failed":
                    errors.append(f"trial {payload['number']}: {payload['error']}")
                    log(f"tune: trial {payload['number']} failed: {payload['error']}")
                else:
                    log(f"tune: trial {payload['number']} {payload['state']}: success "
                        f"{payload['success']:.2f}, final measure "
                        f"{payload['final_measure']:.4g}, objective {payload['value']:.4f}, "
                        f"{payload['wall_s']:.0f} s ({finished[0]}/{cfg.trials})")
            elif kind == "failed":
                errors.append(f"a worker: {type(payload).__name__}: {payload}")
                log(f"tune: a trial's worker failed: {type(payload).__name__}: {payload}")

        be.run(run_trial, items, on_event)
        summary = write_outputs(folder)
    if items and finished[0] == done:
        raise WorkFailed(f"every one of the {len(items)} trials run failed: "
                         f"{'; '.join(errors)}")
    return summary


def _recover_killed(study: Any, log: Any) -> None:
    """Trials left RUNNING by a killed tune (the folder lock is ours, so none is live):
    recorded as failed, their parameters enqueued to be tried first."""
    optuna = optuna_module()
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study._storage.set_trial_user_attr(t._trial_id, "error", "killed while running")
        study._storage.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL)
        if t.params:
            study.enqueue_trial(t.params, skip_if_exists=False)
        again = ("its parameters tried again" if t.params else
                 "it was stopped before drawing its parameters, so none are tried again")
        log(f"tune: trial {t.number} was running when its tune was stopped: recorded as "
            f"failed, {again}")
