"""The ``visreward`` command. It imports everything; nothing imports it."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from visreward.errors import ConfigError, VisrewardError

Handler = Callable[[argparse.Namespace], int]


def _writable_target(path: str) -> Path:
    """Fail before any long work if ``path`` cannot be written; create missing folders."""
    p = Path(path)
    if p.is_dir():
        raise VisrewardError(f"output path {path!r} is a folder; give a file name")
    parent = p.parent if str(p.parent) else Path(".")
    existing = parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise VisrewardError(
            f"output folder {str(parent)!r} cannot be made: {str(existing)!r} is a file"
        )
    if not os.access(existing, os.W_OK):
        raise VisrewardError(f"output folder {str(existing)!r} is not writable")
    parent.mkdir(parents=True, exist_ok=True)
    return p


def _int_at_least(low: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``low``, with an error naming the bad value."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}")
        return v

    return parse


_positive_int = _int_at_least(1)
_nonneg_int = _int_at_least(0)


# -- tasks ------------------------------------------------------------------------------
def _cmd_tasks(args: argparse.Namespace) -> int:
    from visreward.tasks import TASKS

    width = max(len(name) for name in TASKS)
    for name in TASKS:
        t = TASKS.get(name)
        cam = t.camera.name if t.camera else "2d"
        print(f"{name:{width}s} {t.env_id:14s} success: {t.measure_name} < {t.threshold}  "
              f"camera: {cam}")
    return 0


# -- demos ------------------------------------------------------------------------------
def _cmd_demos_collect(args: argparse.Namespace) -> int:
    from visreward.agents.algos import parse_overrides
    from visreward.demos.collect import collect
    from visreward.demos.dataset import save_dataset
    from visreward.tasks import get_task

    task = get_task(args.task, threshold=args.threshold)
    out = _writable_target(args.out)
    ds = collect(
        task, args.episodes, args.seed, random_episodes=args.random, noisy_episodes=args.noisy,
        wander_episodes=args.wander, slow_episodes=args.slow, workers=args.workers,
        expert_options=parse_overrides(args.expert_opt) or None,
    )
    save_dataset(ds, out)
    experts = [e for e in ds.episodes if e.kind == "expert"]
    ok = sum(e.episode_success for e in experts)
    frames = sum(len(e) for e in ds.episodes)
    pos = sum(int(e.success.sum()) for e in ds.episodes)
    print(
        f"wrote {out}: {len(ds.episodes)} episodes, {frames} frames "
        f"({pos} labelled success), expert episode success {ok}/{len(experts)}"
    )
    return 0


def _cmd_demos_show(args: argparse.Namespace) -> int:
    from visreward.demos.dataset import load_dataset
    from visreward.demos.show import write_contact_sheet

    ds = load_dataset(args.path)
    out = _writable_target(args.out or str(Path(args.path).with_suffix(".png")))
    write_contact_sheet(ds, out, max_episodes=args.episodes, frames_per_episode=args.frames)
    print(f"wrote {out}")
    return 0


def _cmd_demos_info(args: argparse.Namespace) -> int:
    from visreward.demos.dataset import load_dataset

    ds = load_dataset(args.path)
    kinds: dict[str, int] = {}
    for e in ds.episodes:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    info = {
        "task": ds.task,
        "seed": ds.seed,
        "episodes": kinds,
        "frames": sum(len(e) for e in ds.episodes),
        "image_shape": ds.image_shape,
        "created_by": ds.created_by,
    }
    print(json.dumps(info, indent=2))
    return 0


def _cmd_demos_import(args: argparse.Namespace) -> int:
    from visreward.demos.dataset import save_dataset
    from visreward.demos.importer import import_recordings

    out = _writable_target(args.out)
    ds = import_recordings(args.src, args.task, args.labels, fit=args.fit)
    save_dataset(ds, out)
    frames = sum(len(e) for e in ds.episodes)
    pos = sum(int(e.success.sum()) for e in ds.episodes)
    labels = f"{pos} labelled success" if ds.labelled else "unlabelled"
    print(f"wrote {out}: {len(ds.episodes)} recorded episodes, {frames} frames ({labels})")
    return 0


def _cmd_demos_label(args: argparse.Namespace) -> int:
    from visreward.demos.dataset import load_dataset
    from visreward.demos.label import write_label_page

    ds = load_dataset(args.path)
    clf = None
    if args.classifier:
        from visreward.classifiers import SuccessClassifier

        clf = SuccessClassifier.load(args.classifier)
    out = _writable_target(args.out or str(Path(args.path).with_suffix(".html")))
    write_label_page(ds, out, clf, dataset_name=Path(args.path).name,
                     classifier_name=Path(args.classifier).name if args.classifier else "")
    print(f"wrote {out}: open it in a browser, label, and save the labels file")
    return 0


def _cmd_demos_relabel(args: argparse.Namespace) -> int:
    from visreward.demos.dataset import load_dataset, save_dataset
    from visreward.demos.labels import read_labels, relabel, relabel_target

    ds = load_dataset(args.path)
    labels = read_labels(args.labels)
    out = _writable_target(args.out or str(relabel_target(args.path)))
    new = relabel(ds, labels, args.labels, source=args.path)
    save_dataset(new, out)
    pos = sum(int(e.success.sum()) for e in new.episodes)
    frames = sum(len(e) for e in new.episodes)
    print(f"wrote {out}: {len(new.episodes)} episodes, {frames} frames ({pos} labelled success)")
    return 0


# -- agents -----------------------------------------------------------------------------
def _cmd_train(args: argparse.Namespace) -> int:
    from visreward.agents import RunSpec, parse_overrides
    from visreward.agents.train import train_run

    bc_only = args.control == "bc-only"  # no RL step, so no reward is read
    if args.steps is None and not bc_only:
        raise ConfigError("--steps is required (environment steps to train, > 0)")
    if args.reward is None and not bc_only:
        raise ConfigError("--reward is required (see `visreward train --help`)")
    spec = RunSpec(
        task=args.task,
        algo=args.algo,
        reward=args.reward or "constant",
        seed=args.seed,
        steps=0 if args.steps is None else args.steps,
        classifier=args.classifier,
        overrides=parse_overrides(args.set),
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        checkpoint_every=args.checkpoint_every,
        threshold=args.threshold,
        engine=args.engine,
        refine=args.refine,
        refine_every=args.refine_every,
        queries=args.queries,
        demos=args.demos,
        refine_options=parse_overrides(args.refine_opt),
        demo_ratio=args.demo_ratio,
        demo_kinds=args.demo_kinds.split(",") if args.demo_kinds else None,
        demo_episodes=args.demo_episodes,
        control=args.control or "",
    )
    result = train_run(
        spec,
        args.out,
        resume=args.resume,
        n_envs=args.n_envs,
        torch_threads=args.torch_threads,
        verbose=0 if args.quiet else 1,
        command=["visreward", *sys.argv[1:]],
    )
    print(json.dumps(result, indent=2))
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from visreward.agents.evaluate import evaluate_run
    from visreward.io import read_json
    from visreward.provenance import foreign_origin

    cfg = Path(args.run_dir) / "config.json"
    if cfg.exists():
        why = foreign_origin(read_json(cfg).get("written_by"))
        if why:
            print(
                f"visreward: warning: {args.run_dir!r} may not be yours: {why}. Loading a "
                f"run's model.zip unpickles it, which can run code: evaluate only run "
                f"folders from people you trust.",
                file=sys.stderr,
            )
    result = evaluate_run(args.run_dir, args.episodes, progress=not args.quiet)
    keys = (
        "slug",
        "episodes",
        "success_rate",
        "mean_episode_length",
        "mean_return",
        "test_ms_per_step",
    )
    print(json.dumps({k: result[k] for k in keys}, indent=2))
    return 0


# -- classifiers ------------------------------------------------------------------------
def _cmd_classifier_train(args: argparse.Namespace) -> int:
    from visreward.agents.algos import parse_overrides
    from visreward.classifiers.train import train_and_score
    from visreward.demos.dataset import load_dataset
    from visreward.report.table2 import write_table2
    from visreward.tasks import get_task

    train, test = load_dataset(args.train), load_dataset(args.test)
    # recorded demos (`demos import`) name their own task: no registered task is needed
    task_name = args.task if train.recorded else get_task(args.task).name
    out = _writable_target(args.out)
    for name, ds in (("--train", train), ("--test", test)):
        if ds.task_name != task_name:
            raise VisrewardError(
                f"{name} demonstrations are of task {ds.task_name!r}, not {task_name!r}"
            )
    metrics = train_and_score(train, test, args.arch, out, out.with_suffix(".json"),
                              Path(args.train), **parse_overrides(args.set))
    write_table2({task_name: {metrics["arch"]: metrics}}, out.with_suffix(".md"))
    keys = ("accuracy", "precision", "recall", "f1", "roc_auc", "pr_auc", "brier", "ece")
    print(json.dumps({k: metrics.get(k) for k in keys}, indent=2))
    print(f"wrote {out}, {out.with_suffix('.json')}, {out.with_suffix('.md')}")
    return 0


def _cmd_classifier_evaluate(args: argparse.Namespace) -> int:
    from visreward.classifiers import SuccessClassifier, evaluate_classifier
    from visreward.demos.dataset import load_dataset

    clf = SuccessClassifier.load(args.path)
    ds = load_dataset(args.demos)
    clf.check_compatible(ds.task_name, ds.camera, int(ds.task.get("revision", 1)))
    metrics = evaluate_classifier(clf, ds)
    print(json.dumps(metrics, indent=2, default=str))
    return 0


# -- study ------------------------------------------------------------------------------
def _cmd_study_run(args: argparse.Namespace) -> int:
    from visreward.agents.algos import parse_overrides
    from visreward.study import load_config, run_study

    cfg = load_config(args.config, parse_overrides(args.override))
    out = args.out or f"studies/{cfg.name}"
    if args.dry_run:
        from visreward.study import dry_run

        print(dry_run(cfg, out))
        return 0
    report = run_study(cfg, out, backend=args.backend, workers=args.workers, address=args.address)
    print(f"report: {report}")
    return 0


def _cmd_study_status(args: argparse.Namespace) -> int:
    from visreward.study import study_status

    print(study_status(args.dir))
    return 0


def _cmd_study_report(args: argparse.Namespace) -> int:
    from visreward.report import gather_results, write_report

    if not (Path(args.dir) / "runs").exists():
        raise VisrewardError(f"{args.dir!r} is not a study folder (no runs/)")
    if (Path(args.dir) / "study.json").exists():  # only the current grid's finished runs
        from visreward.study import current_results

        gather_results(args.dir, current_results(args.dir))
    else:
        gather_results(args.dir)
    print(f"wrote {write_report(args.dir)}")
    return 0


# -- tuning -----------------------------------------------------------------------------
def _cmd_tune(args: argparse.Namespace) -> int:
    from visreward.tune.report import show

    if args.show:
        print(show(args.show))
        return 0
    if args.compare:
        from visreward.tune.validate import compare

        print(compare(args.compare), end="")
        return 0
    if args.validate:
        from visreward.tune.validate import table, validate

        try:
            seeds = [int(x) for x in (args.seeds or "").split(",") if x.strip()]
        except ValueError:
            raise ConfigError(f"--seeds must be integers separated by commas, got "
                              f"{args.seeds!r}") from None
        summary = validate(args.validate, seeds, steps=args.steps,
                           episodes=args.episodes, workers=args.workers,
                           backend=args.backend, address=args.address,
                           command=["visreward", *sys.argv[1:]])
        print(table(summary))
        return 0
    missing = [f"--{k}" for k in ("task", "algo", "trials", "steps") if getattr(args, k) is None]
    if missing:
        raise ConfigError(f"visreward tune needs {', '.join(missing)} (or --show DIR)")
    from visreward.tune import TuneConfig, tune

    cfg = TuneConfig(
        task=args.task, algo=args.algo, reward=args.reward, trials=args.trials,
        steps=args.steps, engine=args.engine, seed=args.seed, eval_every=args.eval_every,
        eval_episodes=args.eval_episodes, last_points=args.last_points,
        params=tuple(p for p in (args.params or "").split(",") if p), space=args.space,
        pruner=args.pruner, prune_warmup=args.prune_warmup,
        startup_trials=args.startup_trials, classifier=args.classifier,
        threshold=args.threshold, packaged_first=not args.no_packaged_first,
    )
    out = args.out or f"tunes/{cfg.task}-{cfg.algo}-{cfg.reward}"
    summary = tune(cfg, out, backend=args.backend, workers=args.workers,
                   address=args.address, command=["visreward", *sys.argv[1:]])
    print(show(out))
    print(json.dumps({k: summary[k] for k in ("folder", "trials", "complete", "pruned",
                                              "failed")}))
    return 0


def _add_tasks_and_demos(sub: Any) -> None:
    """``tasks`` and ``demos collect / show / info / import / label / relabel``."""
    s = sub.add_parser("tasks", help="list the registered tasks")
    s.set_defaults(func=_cmd_tasks)

    demos = sub.add_parser("demos", help="collect and inspect demonstrations")
    dsub = demos.add_subparsers(dest="demos_command", required=True)
    c = dsub.add_parser("collect", help="record scripted-expert demonstrations to HDF5")
    c.add_argument("--task", required=True)
    c.add_argument(
        "--episodes",
        type=_positive_int,
        default=10,
        help="expert episodes (paper: 10 for training, 10 for testing)",
    )
    c.add_argument(
        "--seed",
        type=int,
        default=0,
        help="base seed; episode i uses seed+i (use e.g. 1000000 for a test set)",
    )
    c.add_argument("--random", type=_nonneg_int, default=0, help="extra random-action episodes")
    c.add_argument("--noisy", type=_nonneg_int, default=0, help="extra noisy-expert episodes")
    c.add_argument("--wander", type=_nonneg_int, default=0,
                   help="extra episodes of random actions held 10 steps each")
    c.add_argument("--slow", type=_nonneg_int, default=0,
                   help="extra slow-expert episodes (the expert's actions scaled by 0.1-0.3)")
    c.add_argument("--threshold", type=float, default=None, help="override the success threshold")
    c.add_argument("--expert-opt", action="append", default=[], metavar="KEY=VALUE",
                   help="a keyword of the task's scripted expert (repeatable), e.g. "
                   "pusher's corner=1 (a study's expert_options)")
    c.add_argument("--workers", type=_positive_int, default=1,
                   help="processes that record the episodes (the same episodes, sooner)")
    c.add_argument("--out", required=True, help="output .h5 file")
    c.set_defaults(func=_cmd_demos_collect)
    sh = dsub.add_parser("show", help="write a PNG contact sheet of a dataset")
    sh.add_argument("path")
    sh.add_argument("--out", default=None, help="PNG path (default: beside the dataset)")
    sh.add_argument("--episodes", type=_positive_int, default=8)
    sh.add_argument("--frames", type=_positive_int, default=10)
    sh.set_defaults(func=_cmd_demos_show)
    inf = dsub.add_parser("info", help="print a dataset's metadata")
    inf.add_argument("path")
    inf.set_defaults(func=_cmd_demos_info)
    _add_demos_labels(dsub)


def _add_demos_labels(dsub: Any) -> None:
    """``demos import / label / relabel``: recordings and a person's labels."""
    im = dsub.add_parser(
        "import", help="turn your own videos or frame folders into a dataset (docs/own_robot.md)"
    )
    im.add_argument("src", help="a folder of videos, or of frame folders (one per episode)")
    im.add_argument("--task", required=True, help="your task's name (need not be registered)")
    im.add_argument(
        "--labels", default=None,
        help="labels file (JSON, visreward-labels v1); without it the dataset is unlabelled",
    )
    im.add_argument(
        "--fit", choices=("error", "resize", "center-crop"), default="error",
        help="frames not 160x160: refuse (default), resize whole, or crop the centred "
        "square and resize",
    )
    im.add_argument("--out", required=True, help="output .h5 file")
    im.set_defaults(func=_cmd_demos_import)
    lb = dsub.add_parser("label", help="write a self-contained HTML page to label episodes")
    lb.add_argument("path")
    lb.add_argument("--out", default=None, help="HTML path (default: beside the dataset)")
    lb.add_argument("--classifier", default=None, help="checkpoint whose P(success) is shown")
    lb.set_defaults(func=_cmd_demos_label)
    rl = dsub.add_parser("relabel", help="give a dataset the success labels of a labels file")
    rl.add_argument("path")
    rl.add_argument("labels", help="labels file (JSON, as saved by the labelling page)")
    rl.add_argument(
        "--out", default=None,
        help="output .h5 (default: NAME-relabelled.h5 beside it; the input is replaced "
        "only when --out names it)",
    )
    rl.set_defaults(func=_cmd_demos_relabel)


def _add_train(sub: Any) -> None:
    """``train``: one agent."""
    t = sub.add_parser("train", help="train one agent (task x algorithm x reward x seed)")
    t.add_argument("--task", required=True)
    t.add_argument("--algo", required=True, help="ddpg, td3, sac or ppo")
    t.add_argument(
        "--reward",
        default=None,
        help="dense, sparse, visual-dense, visual-sparse, visual-progress, visual-logit, or "
        "constant (a control: -1 on every step); required but with --control bc-only",
    )
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--steps", type=int, default=None,
                   help="environment steps (> 0; required but with --control bc-only)")
    t.add_argument("--classifier", default=None, help="classifier checkpoint (visual rewards)")
    t.add_argument("--out", required=True, help="run folder")
    t.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    t.add_argument("--n-envs", type=_positive_int, default=None)
    t.add_argument("--eval-every", type=_positive_int, default=5000)
    t.add_argument("--eval-episodes", type=_positive_int, default=10)
    t.add_argument("--checkpoint-every", type=_positive_int, default=10000)
    t.add_argument("--threshold", type=float, default=None)
    t.add_argument("--engine", default="sb3", help="training engine: sb3 (PyTorch) or sbx (JAX)")
    t.add_argument("--refine", default="off",
                   help="visual rewards: off (the paper's fixed classifier), vice (policy "
                   "frames as negatives) or query (label the highest-P frames)")
    t.add_argument("--refine-every", type=int, default=2500,
                   help="environment steps between refinement rounds")
    t.add_argument("--queries", type=int, default=100, help="label budget of --refine query")
    t.add_argument("--demos", default=None,
                   help="demonstrations (.h5) for --refine and --demo-ratio (default: the "
                   "classifier's training data, as recorded in it)")
    t.add_argument("--demo-ratio", type=float, default=0.0, metavar="R",
                   help="off-policy runs: the share of every batch drawn from the "
                   "demonstrations' transitions, in [0, 1) (0: none, the paper's setting)")
    t.add_argument("--demo-kinds", default=None, metavar="K1,K2",
                   help="the episode kinds --demo-ratio learns from (default: "
                   "expert,slow-expert)")
    t.add_argument("--demo-episodes", type=_positive_int, default=None, metavar="N",
                   help="learn from the first N demonstration episodes of --demo-kinds only")
    t.add_argument("--control", default=None, choices=("bc-only", "no-demo-batch"),
                   help="a control arm of a --demo-ratio run: bc-only (its cloned actor, "
                   "evaluated with no RL step) or no-demo-batch (its recipe with no "
                   "demonstration rows in the batch and no BC term)")
    t.add_argument("--refine-opt", action="append", default=[], metavar="KEY=VALUE",
                   help="a refinement setting (repeatable): updates, batch_size, lr, mixup, "
                   "label_smoothing, window (see the README)")
    t.add_argument("--threads", "--torch-threads", dest="torch_threads", type=_positive_int,
                   default=1, help="PyTorch / XLA threads (1 is fastest for small networks)")
    t.add_argument("--quiet", action="store_true")
    t.add_argument("set", nargs="*", metavar="key=value", help="hyperparameter overrides")
    t.set_defaults(func=_cmd_train)


def _add_tune(sub: Any) -> None:
    """``tune``: a hyperparameter search, its validation and its table."""
    tu = sub.add_parser("tune", help="search one task x algorithm x reward's hyperparameters "
                        "(Optuna: TPE, pruned by the learning curve)")
    tu.add_argument("--show", metavar="DIR", default=None,
                    help="print a tuning's trials, best entry and importances; run nothing")
    tu.add_argument("--validate", metavar="DIR", default=None,
                    help="train the packaged and the tuned entry of a tuning on --seeds it "
                    "never used, at its budget (or --steps), and compare their test success")
    tu.add_argument("--compare", metavar="DIR", nargs="+", default=None,
                    help="print one table of several tunings' validations (packaged vs "
                    "tuned per task and algorithm); run nothing")
    tu.add_argument("--seeds", default=None, metavar="S1,S2",
                    help="--validate: the seeds (not the tuning's --seed)")
    tu.add_argument("--episodes", type=_positive_int, default=100,
                    help="--validate: test episodes per run")
    tu.add_argument("--task")
    tu.add_argument("--algo", help="ddpg, td3, sac or ppo")
    tu.add_argument("--reward", default="dense", help="the reward the trials train on")
    tu.add_argument("--trials", type=int, help="trials in all (>= 1)")
    tu.add_argument("--steps", type=int, help="environment steps per trial")
    tu.add_argument("--engine", default="sb3", help="sb3 (PyTorch) or sbx (JAX)")
    tu.add_argument("--seed", type=int, default=0, help="every trial's training seed")
    tu.add_argument("--eval-every", type=_positive_int, default=None,
                    help="steps between curve points (default: a tenth of --steps)")
    tu.add_argument("--eval-episodes", type=_positive_int, default=10)
    tu.add_argument("--last-points", type=int, default=3,
                    help="curve points the objective averages")
    tu.add_argument("--params", default=None, metavar="K1,K2",
                    help="tune only these keys of the search space")
    tu.add_argument("--space", default=None, help="a search-space YAML (default: packaged)")
    tu.add_argument("--pruner", default="median", help="median, none or threshold=X")
    tu.add_argument("--prune-warmup", type=int, default=None,
                    help="steps before any pruning (default: a third of --steps)")
    tu.add_argument("--startup-trials", type=int, default=5,
                    help="random trials before TPE (and before the median pruner prunes)")
    tu.add_argument("--no-packaged-first", action="store_true",
                    help="do not make the packaged entry a new tuning's first trial")
    tu.add_argument("--classifier", default=None, help="a visual reward's classifier")
    tu.add_argument("--threshold", type=float, default=None)
    tu.add_argument("--backend", choices=("local", "ray"), default="local")
    tu.add_argument("--workers", type=_positive_int, default=1)
    tu.add_argument("--address", default=None, help="Ray cluster address (ray backend)")
    tu.add_argument("--out", default=None, help="tuning folder (default: tunes/TASK-ALGO-REWARD)")
    tu.set_defaults(func=_cmd_tune)


def _add_evaluate_and_classifier(sub: Any) -> None:
    """``evaluate`` and ``classifier train / evaluate``."""
    e = sub.add_parser("evaluate", help="evaluate a trained run on seeded test episodes")
    e.add_argument("run_dir")
    e.add_argument("--episodes", type=_positive_int, default=1000)
    e.add_argument("--quiet", action="store_true")
    e.set_defaults(func=_cmd_evaluate)

    cl = sub.add_parser("classifier", help="train and score success classifiers")
    csub = cl.add_subparsers(dest="classifier_command", required=True)
    ct = csub.add_parser("train", help="train a classifier on demos, score it on test demos")
    ct.add_argument("--task", required=True)
    ct.add_argument("--arch", default="tcnn", help="cnn, tcnn, tcnn-paper, fast, ...")
    ct.add_argument("--train", required=True, help="training demonstrations (.h5)")
    ct.add_argument("--test", required=True, help="test demonstrations (.h5)")
    ct.add_argument("--out", required=True, help="checkpoint path (.pt); scores beside it")
    ct.add_argument(
        "set",
        nargs="*",
        metavar="key=value",
        help="training options (epochs=, seed=, batch_size=, augment=, ...)",
    )
    ct.set_defaults(func=_cmd_classifier_train)
    ce = csub.add_parser("evaluate", help="rescore a saved classifier on any demonstrations")
    ce.add_argument("path")
    ce.add_argument("--demos", required=True)
    ce.set_defaults(func=_cmd_classifier_evaluate)


def _add_study(sub: Any) -> None:
    """``study run / status / report``."""
    st = sub.add_parser("study", help="run a grid of runs and report it like the paper")
    ssub = st.add_subparsers(dest="study_command", required=True)
    sr = ssub.add_parser("run", help="run (or resume) a study")
    from visreward.study.config import PRESETS

    sr.add_argument("config", help=f"a preset ({', '.join(PRESETS)}) or a YAML file")
    sr.add_argument("--out", default=None, help="study folder (default: studies/<name>)")
    sr.add_argument("--backend", choices=("local", "ray"), default=None)
    sr.add_argument("--workers", type=_positive_int, default=None)
    sr.add_argument("--address", default=None, help="Ray cluster address (ray backend)")
    sr.add_argument(
        "--dry-run",
        action="store_true",
        help="list what would be kept, continued, redone or run; change nothing",
    )
    sr.add_argument(
        "--override",
        action="append",
        default=[],
        metavar="key=value",
        help="override a config key (YAML value), e.g. steps={pendulum: 500}; a dotted key "
        "sets one nested entry, e.g. overrides.sac.gamma=0.98",
    )
    sr.set_defaults(func=_cmd_study_run)
    ss = ssub.add_parser("status", help="print a study's progress from its files")
    ss.add_argument("dir")
    ss.set_defaults(func=_cmd_study_status)
    sp = ssub.add_parser("report", help="write report.md from a study's stored results")
    sp.add_argument("dir")
    sp.set_defaults(func=_cmd_study_report)


def build_parser() -> argparse.ArgumentParser:
    from visreward import __version__

    p = argparse.ArgumentParser(prog="visreward", description=__doc__)
    p.add_argument("--version", action="version", version=f"visreward {__version__}")
    p.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import a module (name, module:function or .py path) that registers tasks of "
        "your own, before the command; repeatable (also: VISREWARD_PLUGINS=a,b)",
    )
    sub = p.add_subparsers(dest="command", required=True)

    _add_tasks_and_demos(sub)
    _add_train(sub)
    _add_tune(sub)
    _add_evaluate_and_classifier(sub)
    _add_study(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Handler = args.func
    try:
        from visreward.devices import requested
        from visreward.plugins import load_plugins

        requested()  # a bad VISREWARD_DEVICE: one error before any work
        load_plugins(args.plugin)
        return func(args)
    except VisrewardError as exc:
        print(f"visreward: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. `head`, which closed early
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout
        return 1


if __name__ == "__main__":
    sys.exit(main())
