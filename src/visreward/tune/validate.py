"""``visreward tune --validate DIR``: the tuned entry against the packaged one, at an equal
budget, on seeds the tuning never trained on, each run evaluated on test episodes.

Writes ``DIR/validation/{packaged,tuned}/seed<N>/`` (run folders: a killed validation
resumes, and a finished run is not redone) and ``DIR/validation.md`` / ``.json``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from visreward.agents.spec import RunSpec
from visreward.errors import ConfigError
from visreward.io import read_json, write_json_atomic, write_text_atomic
from visreward.study.work import RunItem, driver_plugins
from visreward.tune.report import best_trial, load_best
from visreward.tune.storage import open_study

ARMS = ("packaged", "tuned")


def run_folder(folder: Path, arm: str, seed: int) -> Path:
    """The run folder of one arm's validation on one seed."""
    return folder / "validation" / arm / f"seed{seed}"


def _validate_one(item: RunItem) -> dict[str, Any]:
    """Train (or resume) one run folder and evaluate it; picklable for the backends."""
    item.start()  # the driver's plugins: a plugin task's runs need them
    from visreward.agents.evaluate import evaluate_run
    from visreward.agents.train import train_run

    spec = RunSpec.from_dict(item.spec)
    run_dir = Path(item.run_dir)
    train = train_run(spec, run_dir, resume=True, torch_threads=item.threads,
                      command=item.argv)
    done = run_dir / "eval.json"
    ev = read_json(done) if done.exists() else {}
    if ev.get("episodes") != item.eval_episodes:
        ev = evaluate_run(run_dir, item.eval_episodes, progress=False)
    return {"arm": item.arm, "seed": spec.seed, "success_rate": ev["success_rate"],
            "mean_episode_length": ev["mean_episode_length"], "wall_s": train["wall_s"],
            "steps_per_s": train["steps_per_s"]}


def _items(cfg: dict[str, Any], tuned: dict[str, Any], seeds: list[int], steps: int,
           every: int, episodes: int, folder: Path, threads: int,
           command: list[str] | None) -> list[RunItem]:
    """One run per arm (packaged, tuned) and seed."""
    items = []
    plugins, plugin_path = driver_plugins()
    argv = None if command is None else tuple(command)
    for arm in ARMS:
        for seed in seeds:
            spec = RunSpec(task=cfg["task"], algo=cfg["algo"], reward=cfg["reward"], seed=seed,
                           steps=steps, classifier=cfg.get("classifier"),
                           overrides=dict(tuned) if arm == "tuned" else {},
                           eval_every=every, eval_episodes=int(cfg["eval_episodes"]),
                           checkpoint_every=max(every, steps // 4),
                           threshold=cfg.get("threshold"), engine=cfg["engine"])
            items.append(RunItem(spec=spec.to_dict(), arm=arm, eval_episodes=episodes,
                                 run_dir=str(run_folder(folder, arm, seed)), threads=threads,
                                 command=argv, plugins=plugins, plugin_path=plugin_path))
    return items


def _summary(cfg: dict[str, Any], folder: Path, seeds: list[int], steps: int, episodes: int,
             win: Any, best: Any, tuned: dict[str, Any],
             results: list[dict[str, Any]]) -> dict[str, Any]:
    # the packaged entry as it was when this validation trained (the YAML may adopt the
    # tuned one later, after which a new validation would compare it with itself)
    packaged = read_json(run_folder(folder, "packaged", seeds[0]) / "config.json")["hyperparams"]
    summary = {"task": cfg["task"], "algo": cfg["algo"], "reward": cfg["reward"],
               "engine": cfg["engine"], "steps": steps, "episodes": episodes,
               "seeds": seeds, "tuned_trial": win.number, "tuned_entry": best,
               "packaged_hyperparams": packaged, "tuned_hyperparams": tuned, "runs": sorted(
                   results, key=lambda r: (ARMS.index(r["arm"]), r["seed"]))}
    for arm in ARMS:
        rates = [r["success_rate"] for r in results if r["arm"] == arm]
        summary[arm] = {"mean_success": float(np.mean(rates)), "min_success": min(rates),
                        "max_success": max(rates)}
    return summary


def validate(folder: str | Path, seeds: list[int], steps: int | None = None,
             episodes: int = 100, workers: int = 1, backend: str = "local",
             address: str | None = None, eval_every: int | None = None,
             command: list[str] | None = None, log: Any = print) -> dict[str, Any]:
    """Train the packaged and the tuned entry on ``seeds`` for ``steps`` (default: the
    tuning's), evaluate each on ``episodes`` test episodes, write the table."""
    from visreward.study.backends import make_backend, threads_per_worker

    folder = Path(folder)
    study = open_study(folder)
    cfg = study.user_attrs["config"]
    best = load_best(folder)[cfg["task"]]
    # the best trial's resolved hyperparameters, whole: best.yaml holds what differs from the
    # file's default (a task block), which as overrides would keep the packaged task keys
    win = best_trial(study)  # not None: load_best found its best.yaml
    tuned = read_json(folder / win.user_attrs["run_dir"] / "config.json")["hyperparams"]
    used = int(cfg["seed"])
    if not seeds:
        raise ConfigError("--seeds needs at least one seed")
    if used in seeds:
        raise ConfigError(f"seed {used} trained every trial of the tuning; validate on other "
                          f"seeds (e.g. --seeds {used + 1},{used + 2},{used + 3})")
    steps = int(steps or cfg["steps"])
    every = eval_every or cfg.get("eval_every") or max(1, steps // 10)
    be = make_backend(backend, workers, address)
    threads = threads_per_worker(workers) if backend == "local" else 1
    items = _items(cfg, tuned, seeds, steps, every, episodes, folder, threads, command)
    log(f"tune: validating {cfg['algo']} on {cfg['task']}: packaged vs tuned, seeds "
        f"{seeds}, {steps} steps, {episodes} test episodes each ({len(items)} runs)")
    results: list[dict[str, Any]] = []
    failed: list[str] = []

    def on_event(kind: str, item: RunItem, payload: Any) -> None:
        if kind == "done":
            results.append(payload)
            log(f"tune: {payload['arm']} seed {payload['seed']}: success "
                f"{payload['success_rate']:.2f} ({len(results)}/{len(items)})")
        elif kind == "failed":
            failed.append(f"{item.run_dir}: {type(payload).__name__}: {payload}")
            log(f"tune: {failed[-1]}")

    be.run(_validate_one, items, on_event)
    if failed:
        raise ConfigError(f"{len(failed)} validation run(s) failed (run the same command to "
                          f"resume): {'; '.join(failed)}")
    summary = _summary(cfg, folder, seeds, steps, episodes, win, best, tuned, results)
    write_json_atomic(folder / "validation.json", summary)
    write_text_atomic(folder / "validation.md", table(summary, command))
    return summary


def table(summary: dict[str, Any], command: list[str] | None = None) -> str:
    seeds = summary["seeds"]
    head = (f"{summary['algo']} on {summary['task']} ({summary['reward']}, engine "
            f"{summary['engine']}), {summary['steps']} steps, success over "
            f"{summary['episodes']} test episodes per seed")
    lines = [head, "", "| entry | " + " | ".join(f"seed {s}" for s in seeds) + " | mean |",
             "|---|" + "---|" * (len(seeds) + 1)]
    for arm in ARMS:
        by = {r["seed"]: r["success_rate"] for r in summary["runs"] if r["arm"] == arm}
        cells = [f"{by[s]:.0%}" for s in seeds]
        lines.append(f"| {arm} | " + " | ".join(cells) +
                     f" | {summary[arm]['mean_success']:.0%} |")
    if command:
        lines += ["", "Command: " + " ".join(command)]
    return "\n".join(lines) + "\n"


def _hyperparams(folder: Path, summary: dict[str, Any], arm: str) -> Any:
    """An arm's resolved hyperparameters: recorded in the summary, or (validations written
    before they were) in its first run folder's config.json."""
    if f"{arm}_hyperparams" in summary:
        return summary[f"{arm}_hyperparams"]
    run = run_folder(folder, arm, summary["seeds"][0]) / "config.json"
    return read_json(run)["hyperparams"] if run.is_file() else None


def _compare_row(s: dict[str, Any]) -> str:
    """One validation summary as a row of ``compare``'s table, the better mean in bold."""
    gain = s["tuned"]["mean_success"] - s["packaged"]["mean_success"]
    win = "tuned" if gain > 0 else "packaged" if gain < 0 else None
    cells = []
    for arm in ARMS:
        runs = [r for r in s["runs"] if r["arm"] == arm]
        mean = f"{s[arm]['mean_success']:.0%}"
        cells += [" / ".join(f"{r['success_rate']:.0%}" for r in runs),
                  f"**{mean}**" if arm == win else mean]
    speeds = [[r["steps_per_s"] for r in s["runs"] if r["arm"] == arm] for arm in ARMS]
    speed = " / ".join(f"{min(v):.0f}-{max(v):.0f}" for v in speeds)
    return (f"| {s['task']} | {s['algo']} | {s['reward']} | {s['steps']} | "
            + " | ".join(cells) + f" | {100 * gain:+.0f} points | {speed} |")


def compare(folders: list[str | Path]) -> str:
    """One markdown table of several tunings' validations (``visreward tune --compare``):
    per task and algorithm, the packaged and the tuned entry's test success per seed and
    mean, and their training speed, at the validation's equal budget."""
    if not folders:
        raise ConfigError("--compare needs at least one tuning folder")
    rows = ["| task | algorithm | reward | steps | packaged: per seed | packaged: mean | "
            "tuned: per seed | tuned: mean | tuned - packaged | steps/s packaged / tuned |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    notes = []
    seeds: set[tuple[int, ...]] = set()
    for folder in map(Path, folders):
        path = folder / "validation.json"
        if not path.is_file():
            raise ConfigError(f"{folder} has no validation.json: run `visreward tune "
                              f"--validate {folder} --seeds ...` first")
        try:
            s = json.loads(path.read_text())
            rows.append(_compare_row(s))
            seeds.add(tuple(s["seeds"]))
            packaged = _hyperparams(folder, s, "packaged")
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            raise ConfigError(f"{path} is not a validation summary ({exc!r}); rerun "
                              f"`visreward tune --validate {folder}`") from None
        if packaged is not None and packaged == _hyperparams(folder, s, "tuned"):
            notes.append(f"{folder}: the packaged entry was already the tuned one when it "
                         "was validated")
    foot = [f"Seeds {', '.join('/'.join(map(str, t)) for t in sorted(seeds))} (never used by "
            "the tunings); success over each validation's test episodes."]
    return "\n".join(rows + [""] + foot + [f"Note: {n}." for n in notes]) + "\n"
