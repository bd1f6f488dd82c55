"""``visreward study run``: the stages in order, each skipped when its outputs match.

Stages: demos -> classifiers -> classifier scores -> agents (train + evaluate, on a
backend) -> results table -> report.
"""

from __future__ import annotations

import itertools
import json
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from visreward.agents.callbacks import format_left, progress_line, read_progress
from visreward.agents.spec import RunSpec
from visreward.errors import VisrewardError
from visreward.io import ensure_dir, read_json, remove_leftovers, write_json_atomic
from visreward.locks import FolderLock
from visreward.provenance import provenance
from visreward.rewards import get_reward
from visreward.study.backends import make_backend, threads_per_worker
from visreward.study.config import StudyConfig
from visreward.study.eta import CostModel, time_left
from visreward.study.store import Store
from visreward.study.units import execute_run
from visreward.study.work import RunItem, driver_plugins


class StudyFailed(VisrewardError):
    """Some runs failed; the others finished. The message names the failures."""


def _log(msg: str) -> None:
    print(f"[study {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def _refine_fields(cfg: StudyConfig, mode: str) -> dict[str, Any]:
    """A run's refinement fields: the study's settings for a refining run (``queries`` for
    a ``query`` run only); for the others the defaults, so that a change of
    ``refine_every`` or ``queries`` leaves the runs that ignore it done."""
    if mode == "off":
        return {}
    queries = {"queries": cfg.queries} if mode == "query" else {}  # vice asks for none
    return {"refine": mode, "refine_every": cfg.refine_every, **queries,
            "refine_options": dict(cfg.refine_options)}


def _demo_fields(cfg: StudyConfig, ratio: float) -> dict[str, Any]:
    """A run's demonstration fields: none at ratio 0 (so such runs keep their hashes)."""
    if not ratio:
        return {}
    kinds = None if cfg.demo_kinds is None else list(cfg.demo_kinds)
    return {"demo_ratio": float(ratio), "demo_kinds": kinds, "demo_episodes": cfg.demo_episodes}


def _run_controls(cfg: StudyConfig, reward: str, ratio: float, mode: str) -> tuple[str, ...]:
    """The runs of one grid cell: the run itself (control ``""``) and, for a demonstration
    run without refinement of a reward in ``control_rewards``, its ``no-demo-batch`` arm."""
    ablate = ("no-demo-batch" in cfg.controls and ratio and mode == "off"
              and (cfg.control_rewards is None or reward in cfg.control_rewards))
    return ("", "no-demo-batch") if ablate else ("",)


def _overrides(cfg: StudyConfig, algo: str, control: str) -> dict[str, Any]:
    """The study's overrides of ``algo`` for a run with ``control`` (``""``: none)."""
    from visreward.agents.algos import BC_KEYS

    out = dict(cfg.overrides.get(algo, {}))
    if control:  # no BC term there: a control run refuses its keys (RunSpec.hyperparams)
        for key in BC_KEYS:
            out.pop(key, None)
    return out


def _control_specs(cfg: StudyConfig, task: str, algo: str) -> list[RunSpec]:
    """The ``constant`` and ``bc-only`` controls of one task x algorithm: one run per
    demonstration ratio > 0 and seed."""
    out = []
    for ratio, seed in itertools.product([r for r in cfg.demo_ratio if r], cfg.seeds):
        for control in [c for c in ("constant", "bc-only") if c in cfg.controls]:
            bc_only = control == "bc-only"
            steps = 0 if bc_only else cfg.steps[task]
            out.append(RunSpec(
                task=task, algo=algo, reward="constant", seed=seed, steps=steps,
                overrides=_overrides(cfg, algo, "bc-only" if bc_only else ""),
                eval_every=min(cfg.curve_every, steps or cfg.curve_every),
                eval_episodes=cfg.curve_episodes,
                checkpoint_every=min(cfg.checkpoint_every, steps or cfg.checkpoint_every),
                engine=cfg.engine, control="bc-only" if bc_only else "",
                **_demo_fields(cfg, ratio)))
    return out


def run_specs(cfg: StudyConfig, store: Store) -> list[RunSpec]:
    from visreward.agents.algos import ALGORITHMS

    specs = []
    for task in cfg.tasks:
        for algo in cfg.algorithms:
            off_policy = ALGORITHMS.get(algo).off_policy
            for reward in cfg.rewards:
                takes = cfg.demo_rewards is None or reward in cfg.demo_rewards
                ratios = cfg.demo_ratio if off_policy and takes else (0.0,)
                spec_r = get_reward(reward)
                visual = spec_r.visual
                modes = cfg.refine if visual else ("off",)
                for arch, mode, ratio, seed in itertools.product(
                    cfg.reward_classifiers if visual else (None,), modes, ratios, cfg.seeds
                ):
                    specs += [
                        RunSpec(
                            task=task,
                            algo=algo,
                            reward=reward,
                            seed=seed,
                            steps=cfg.steps[task],
                            classifier=str(store.classifier(task, arch)) if arch else None,
                            overrides=_overrides(cfg, algo, control),
                            eval_every=min(cfg.curve_every, cfg.steps[task]),
                            eval_episodes=cfg.curve_episodes,
                            checkpoint_every=min(cfg.checkpoint_every, cfg.steps[task]),
                            tag=arch or "",
                            engine=cfg.engine,
                            **_refine_fields(cfg, mode),
                            **_demo_fields(cfg, ratio),
                            control=control,
                        )
                        for control in _run_controls(cfg, reward, ratio, mode)
                    ]
            if off_policy:
                specs += _control_specs(cfg, task, algo)
    return specs


def _demo_plan(cfg: StudyConfig, task: str) -> list[tuple[str, int, int, dict[str, int], str]]:
    """``(split, experts, seed, extra episodes, digest)`` of the task's two demo sets; the
    extra episodes are ``collect``'s keyword counts (random, noisy, wander, slow)."""
    from visreward.demos.collect import TEST_SEED, TRAIN_SEED
    from visreward.tasks import get_task

    rev = get_task(task).revision_tag
    opts = cfg.expert_options.get(task)  # only where given, so the other digests stay
    expert = f":expert{json.dumps(opts, sort_keys=True)}" if opts else ""
    out = []
    for split, n, seed, rnd, noisy, wander, slow in (
        ("train", cfg.demos_train, TRAIN_SEED, cfg.demos_random, cfg.demos_noisy,
         cfg.demos_wander, cfg.demos_slow),
        ("test", cfg.demos_test, TEST_SEED, 0, 0, 0, 0),
    ):
        # wander and slow only where used, so the digests of studies without them stay
        w = (f":wander{wander}" if wander else "") + (f":slow{slow}" if slow else "")
        extra = {"random_episodes": rnd, "noisy_episodes": noisy, "wander_episodes": wander,
                 "slow_episodes": slow}
        out.append((split, n, seed, extra,
                    f"{task}:{split}:{n}:{seed}:random{rnd}:noisy{noisy}{w}{rev}{expert}"))
    return out


def _demo_digests(cfg: StudyConfig, task: str) -> list[tuple[str, str]]:
    return [(split, digest) for split, *_, digest in _demo_plan(cfg, task)]


def _classifier_digest(cfg: StudyConfig, task: str, arch: str) -> str:
    """The config hash a classifier of the study must carry (its training data's digest is
    the one the demos stage gives, so this is known before that stage runs)."""
    from visreward.classifiers import ARCHITECTURES

    demos_digest = dict(_demo_digests(cfg, task))["train"]
    arch_cfg = ARCHITECTURES.get(arch).to_dict()  # a change of widths retrains
    return json.dumps([arch, arch_cfg, cfg.classifier_train, demos_digest], sort_keys=True)


def _classifiers_to_train(cfg: StudyConfig, store: Store) -> list[tuple[str, str]]:
    return [
        (t, a)
        for t in cfg.tasks
        for a in cfg.classifiers
        if not (store.matches(store.classifier(t, a), _classifier_digest(cfg, t, a))
                and store.scores(t, a).exists())
    ]


def _demo_workers(cfg: StudyConfig) -> int:
    """Processes that record a study's demonstrations: its local workers, at most one per
    usable core (a Ray study's driver records them on its own machine's cores)."""
    from visreward.study.backends import usable_cores

    return max(1, min(cfg.workers, usable_cores()))


def stage_demos(cfg: StudyConfig, store: Store) -> None:
    from visreward.demos.collect import collect
    from visreward.demos.dataset import save_dataset
    from visreward.tasks import get_task

    for task in cfg.tasks:
        for split, n, seed, extra, digest in _demo_plan(cfg, task):
            path = store.demos(task, split)
            if store.matches(path, digest):
                _log(f"demos {task}/{split}: up to date, skipped")
                continue
            path.parent.mkdir(parents=True, exist_ok=True)
            ds = collect(get_task(task), n, seed, progress=True, workers=_demo_workers(cfg),
                         expert_options=cfg.expert_options.get(task), **extra)
            save_dataset(ds, path)
            store.stamp(path, digest)
            _log(
                f"demos {task}/{split}: {n} expert + {extra['random_episodes']} random + "
                f"{extra['noisy_episodes']} noisy-expert + {extra['wander_episodes']} wander + "
                f"{extra['slow_episodes']} slow-expert episodes -> {path}"
            )


def stage_classifiers(cfg: StudyConfig, store: Store) -> dict[str, dict[str, Any]]:
    """Train every architecture on every task, score it on the test demos (Table 2)."""
    from visreward.classifiers.train import train_and_score
    from visreward.demos.dataset import load_dataset

    table: dict[str, dict[str, Any]] = {}
    for task in cfg.tasks:
        train = test = None
        for arch in cfg.classifiers:
            path, scores = store.classifier(task, arch), store.scores(task, arch)
            train_digest = _classifier_digest(cfg, task, arch)
            if store.matches(path, train_digest) and scores.exists():
                _log(f"classifier {task}/{arch}: up to date, skipped")
                table.setdefault(task, {})[arch] = read_json(scores)
                continue
            if train is None:
                train = load_dataset(store.demos(task, "train"))
                test = load_dataset(store.demos(task, "test"))
            assert test is not None
            metrics = train_and_score(train, test, arch, path, scores,
                                      store.demos(task, "train"), **cfg.classifier_train)
            store.stamp(path, train_digest)
            table.setdefault(task, {})[arch] = metrics
            _log(
                f"classifier {task}/{arch}: trained in {metrics['train_s']:.0f} s, test acc "
                f"{metrics['accuracy']:.3f} F1 {metrics['f1']:.3f}"
            )
    return table


class Progress:
    """The live display: runs done / running / failed / queued and the time left, costed by
    the speed of the finished runs (:mod:`visreward.study.eta`)."""

    def __init__(
        self,
        total: int,
        done: int,
        workers: int,
        model: CostModel | None = None,
        todo: list[RunSpec] | None = None,
    ) -> None:
        self.total, self.done, self.failed = total, done, 0
        self.workers = workers
        self.model = model
        self.queued: dict[str, RunSpec] = {s.slug: s for s in todo or []}
        self.started: dict[str, tuple[RunSpec, float]] = {}

    @property
    def running(self) -> int:
        return len(self.started)

    def start(self, spec: RunSpec) -> None:
        self.queued.pop(spec.slug, None)
        self.started[spec.slug] = (spec, time.perf_counter())

    def finish(self, spec: RunSpec, result: dict[str, Any] | None) -> None:
        self.queued.pop(spec.slug, None)
        self.started.pop(spec.slug, None)
        if result is None:
            self.failed += 1
            return
        self.done += 1
        if self.model is not None:
            self.model.add(result)

    def line(self) -> str:
        # a process pool hands a worker its next item early: at most `workers` really run
        running = min(self.running, self.workers)
        queued = self.total - self.done - self.failed - running
        left = None
        if self.model is not None:
            now = time.perf_counter()
            left = time_left(
                self.model,
                self.queued.values(),
                [(spec, now - t) for spec, t in self.started.values()],
                self.workers,
            )
        return (
            f"runs: {self.done} done, {running} running, {self.failed} failed, "
            f"{queued} queued; about {format_left(left)} left"
        )


ACTIONS = {
    "done": "keep (finished for this config)",
    "extend": "continue (finished at fewer steps: resumes from its final checkpoint; its "
    "old result is kept aside)",
    "stale": "redo (made for another config: kept aside under superseded/, then rerun)",
    "started": "resume (interrupted: continues from its last checkpoint)",
    "failed": "retry (failed before)",
    "queued": "run",
}


def plan(cfg: StudyConfig, store: Store) -> list[tuple[RunSpec, str, str]]:
    """``(spec, state, digest)`` of every run of the grid, from the files alone (see
    :meth:`Store.run_state`). A visual run whose classifier the classifier stage would
    retrain counts as stale."""
    retrain = {str(store.classifier(t, a)) for t, a in _classifiers_to_train(cfg, store)}
    out = []
    for s in run_specs(cfg, store):
        st, digest = store.run_state(s, cfg.eval_episodes)
        if s.classifier in retrain and st in ("done", "extend", "started"):
            st = "stale"
        out.append((s, st, digest))
    return out


def dry_run(cfg: StudyConfig, out: str | Path) -> str:
    """What ``study run`` would do, changing nothing: stages to (re)make and, per run,
    keep / continue / redo / resume / retry / run."""
    store = Store(Path(out))
    lines = [f"{cfg.name} -> {store.root} (dry run: nothing is changed)"]
    for task in cfg.tasks:
        for split, digest in _demo_digests(cfg, task):
            path = store.demos(task, split)
            lines.append(f"  demos {task}/{split}: "
                         + ("up to date" if store.matches(path, digest) else "would be made"))
    retrain = set(_classifiers_to_train(cfg, store))
    for task in cfg.tasks:
        for arch in cfg.classifiers:
            lines.append(f"  classifier {task}/{arch}: "
                         + ("would be trained" if (task, arch) in retrain else "up to date"))
    counts: dict[str, int] = {}
    for spec, st, _ in plan(cfg, store):
        counts[st] = counts.get(st, 0) + 1
        lines.append(f"  {st:8s} {spec.slug}: {ACTIONS[st]}")
    lines.append("runs: " + ", ".join(f"{n} {st}" for st, n in counts.items()))
    return "\n".join(lines)


def run_study(
    cfg: StudyConfig,
    out: str | Path,
    *,
    backend: str | None = None,
    workers: int | None = None,
    address: str | None = None,
    ray_init: dict[str, Any] | None = None,
) -> Path:
    """Run every stage of ``cfg`` into ``out``; raise :class:`StudyFailed` naming failures.

    One ``study run`` at a time writes a study folder (a second one is refused, naming the
    first). Nothing finished is deleted: a run made for another config is kept aside under
    ``superseded/<date-time>/`` and rerun; one finished at fewer steps continues.
    """
    store = Store(ensure_dir(out, "study folder"))
    backend = backend or cfg.backend
    workers = workers or cfg.workers
    # the backend first: a missing Ray fails before anything in the folder changes
    be = make_backend(backend, workers, address, cfg.resources, cfg.max_retries, ray_init)
    with FolderLock(store.root, "study folder"):
        return _run_locked(cfg, store, be, backend, workers)


def _start(cfg: StudyConfig, store: Store, backend: str, workers: int) -> None:
    """Clear what a killed driver left half-written and record the study (``study.json``).
    Each run folder has a lock of its own, and its unit clears it (a Ray worker of the dead
    driver may still be writing there)."""
    for p in remove_leftovers(store.root, skip=("runs",)):
        _log(f"removed {p}, left half-written by an interrupted study run")
    write_json_atomic(store.root / "study.json", {"config": cfg.to_dict(), "command": sys.argv,
                                                  "backend": backend, "workers": workers,
                                                  **provenance()})
    _log(
        f"{cfg.name}: {len(cfg.tasks)} tasks x {len(cfg.algorithms)} algorithms x "
        f"{len(cfg.rewards)} rewards x {len(cfg.seeds)} seeds -> {store.root}"
    )


def _set_aside_outdated(store: Store, todo: list[RunSpec], states: dict[str, str]) -> None:
    """Keep the folders of stale runs, and the results of runs to extend, aside."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    for s in todo:
        if states[s.slug] == "stale":
            dest = store.set_aside(s.slug, stamp)
            _log(f"{s.slug}: made for another config; kept aside in {dest}, rerunning it")
        elif states[s.slug] == "extend":
            dest = store.keep_result_aside(s.slug, stamp)
            _log(f"{s.slug}: finished at fewer steps; continuing it (old result in {dest})")


def _items(cfg: StudyConfig, store: Store, todo: list[RunSpec], digests: dict[str, str],
           workers: int) -> list[RunItem]:
    plugins, plugin_path = driver_plugins()  # each worker imports them first
    return [
        RunItem(
            spec=s.to_dict(), run_dir=str(store.run_dir(s.slug)), root=str(store.root),
            eval_episodes=cfg.eval_episodes, threads=threads_per_worker(workers),
            digest=digests[s.slug],
            # a refining run's positives and a demo run's transitions: the study's training
            # demos (not in its hash, so that moving the study folder leaves its runs done)
            demos=str(store.demos(s.task, "train")) if s.reads_demos else None,
            plugins=plugins, plugin_path=plugin_path,
        )
        for s in todo
    ]


def _run_locked(cfg: StudyConfig, store: Store, be: Any, backend: str, workers: int) -> Path:
    _start(cfg, store, backend, workers)
    stage_demos(cfg, store)
    stage_classifiers(cfg, store)
    planned = plan(cfg, store)
    specs = [s for s, _, _ in planned]
    states = {s.slug: st for s, st, _ in planned}
    digests = {s.slug: d for s, _, d in planned}
    todo = [s for s in specs if states[s.slug] != "done"]
    _set_aside_outdated(store, todo, states)
    model = CostModel(cfg.eval_episodes, _results(store, ((s, states[s.slug]) for s in specs)))
    prog = Progress(len(specs), len(specs) - len(todo), workers, model, todo)
    if todo:
        _log(
            f"agents: {len(todo)} to run ({prog.done} already done) on {backend} "
            f"with {workers} worker(s)"
        )
    failures: list[str] = []

    def on_event(kind: str, item: RunItem, payload: Any) -> None:
        spec = RunSpec.from_dict(item.spec)
        slug = spec.slug
        if kind == "running":
            prog.start(spec)
            _log(f"start {slug} | {prog.line()}")
            return
        prog.finish(spec, payload if kind == "done" else None)
        if kind == "done":
            ev = payload["eval"]
            _log(
                f"done  {slug}: success {ev['success_rate']:.0%}, length "
                f"{ev['mean_episode_length']:.1f} | {prog.line()}"
            )
        else:
            failures.append(slug)
            if not (store.run_dir(slug) / "failed.json").exists():
                store.record_failure(slug, payload)
            _log(f"FAILED {slug}: {payload} | {prog.line()}")

    if todo:
        be.run(execute_run, _items(cfg, store, todo, digests, workers), on_event)

    from visreward.report import gather_results, write_report

    gather_results(store.root, current_results(store.root, cfg))
    report = write_report(store.root)
    _log(f"report: {report}")
    if failures:
        raise StudyFailed(
            f"{len(failures)} run(s) failed (tracebacks in their failed.json): "
            + ", ".join(failures)
        )
    return report


def _stored_config(store: Store) -> StudyConfig:
    meta = store.root / "study.json"
    if not meta.exists():
        raise VisrewardError(f"{str(store.root)!r} is not a study folder (no study.json)")
    from visreward.study.config import parse_config

    stored = dict(read_json(meta)["config"])
    if "reward_classifier" in stored:  # written before reward_classifiers was an axis
        stored["reward_classifiers"] = [stored.pop("reward_classifier")]
    return parse_config(stored, str(meta))


def _run_states(store: Store, cfg: StudyConfig) -> list[tuple[RunSpec, str]]:
    """``(spec, state)`` of every run of the study's grid (see :meth:`Store.run_state`)."""
    return [(s, st) for s, st, _ in plan(cfg, store)]


def _results(store: Store, states: Iterable[tuple[RunSpec, str]]) -> list[dict[str, Any]]:
    """The stored results of the finished runs among ``(spec, state)`` pairs."""
    out = []
    for s, st in states:
        stored = store.stored_result(s.slug) if st == "done" else None
        if stored is not None:
            out.append(stored)
    return out


def current_results(out: str | Path, cfg: StudyConfig | None = None) -> list[Path]:
    """The ``result.json`` of every run of the study's grid that is done for its current
    config. Results outside the grid (a run renamed or dropped from the config) and stale
    ones (done for another config) are left out, so the report never mixes them in."""
    store = Store(Path(out))
    states = _run_states(store, cfg or _stored_config(store))
    return [store.run_dir(s.slug) / "result.json" for s, st in states if st == "done"]


def study_status(out: str | Path, cfg: StudyConfig | None = None) -> str:
    """The runs' states from the files alone, each started run's ``progress.json``, and the
    time left on the study's workers (costed by the speed of its finished runs; a started
    run by the training its progress says it has left, its test episodes not counted, or
    in full when it has no progress yet)."""
    store = Store(Path(out))
    cfg = cfg or _stored_config(store)
    counts = {"done": 0, "extend": 0, "stale": 0, "started": 0, "failed": 0, "queued": 0}
    lines = []
    pairs = _run_states(store, cfg)
    progress: dict[str, dict[str, Any]] = {}
    for spec, st in pairs:
        counts[st] += 1
        row = read_progress(store.run_dir(spec.slug)) if st == "started" else None
        if row is not None:
            progress[spec.slug] = row
        if st in ("started", "failed", "stale", "extend"):
            said = "" if row is None else f": {progress_line(row)} (written {row['written']})"
            lines.append(f"  {st:8s} {spec.slug}{said}")
    head = (
        f"{cfg.name}: {counts['done']} done, {counts['extend']} to continue, "
        f"{counts['stale']} stale, "
        f"{counts['started']} started (running or "
        f"interrupted), {counts['failed']} failed, {counts['queued']} queued "
        f"of {sum(counts.values())} runs"
    )
    left = [spec for spec, st in pairs if st != "done" and spec.slug not in progress]
    if left or progress:
        meta = store.root / "study.json"
        workers = int(read_json(meta).get("workers") or cfg.workers)
        model = CostModel(cfg.eval_episodes, _results(store, pairs))
        known = [row["left_s"] for row in progress.values()]
        rest = None if None in known else time_left(model, left, workers=workers)
        if rest is not None:
            rest += sum(known) / max(workers, 1)
        eta = format_left(rest)
        head += f"; about {eta} left on {workers} worker(s)"
    return "\n".join([head, *lines])
