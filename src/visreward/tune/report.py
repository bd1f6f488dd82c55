"""What a tuning writes, from its database alone: ``trials.csv``, ``best.yaml``,
``importance.json``, ``history.png``; ``visreward tune --show DIR`` prints them again."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import yaml

from visreward.agents.algos import hyperparams
from visreward.errors import ConfigError
from visreward.io import atomic_path, write_json_atomic, write_text_atomic
from visreward.provenance import git_commit
from visreward.tune.space import Dimension, SearchSpace
from visreward.tune.storage import open_study, optuna_module

STATES = {"COMPLETE": "complete", "PRUNED": "pruned", "FAIL": "failed", "RUNNING": "running",
          "WAITING": "waiting"}


def _space_of(config: dict[str, Any]) -> SearchSpace:
    """The space a tuning searched, as its database recorded it."""
    dims = tuple(
        Dimension(**{**d, "choices": tuple(tuple(c) for c in d["choices"]),
                     "also": tuple(d["also"])})
        for d in config["space_dims"])
    return SearchSpace(config["algo"], dims, str(config.get("space") or "packaged"))


def trial_rows(study: Any) -> list[dict[str, Any]]:
    """One row per trial, in trial order."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        a = t.user_attrs
        rows.append({
            "trial": t.number, "state": STATES.get(t.state.name, t.state.name.lower()),
            "objective": None if t.value is None else round(float(t.value), 5),
            "success": a.get("success"), "final_measure": a.get("final_measure"),
            "steps": a.get("steps"), "wall_s": a.get("wall_s"), **t.params,
            "entry": "packaged" if a.get("packaged") else "", "error": a.get("error", ""),
        })
    return rows


def best_trial(study: Any) -> Any:
    """The complete trial of the highest objective (the earliest of equals), or None."""
    optuna = optuna_module()
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    return max(done, key=lambda t: (t.value, -t.number)) if done else None


def best_entry(study: Any) -> tuple[dict[str, Any], str] | None:
    """The best complete trial as ``({task: entry}, comment)``: the entry is what the
    task's block of ``configs/hyperparams/<algo>.yaml`` must hold (the keys differing from
    the file's ``default``) to give that trial's hyperparameters."""
    best = best_trial(study)
    if best is None:
        return None
    config = study.user_attrs["config"]
    space = _space_of(config)
    task, algo = config["task"], config["algo"]
    full = space.apply(hyperparams(algo, task), space.values_of(best.params))
    default = hyperparams(algo, "__none__")
    entry = {k: v for k, v in full.items() if default.get(k, object()) != v}
    states = [t.state.name for t in study.get_trials(deepcopy=False)]
    a = best.user_attrs
    cmd = " ".join(study.user_attrs.get("command") or [])
    commit = (study.user_attrs.get("provenance") or {}).get("git_commit") or git_commit()
    comment = (
        f"Tuned by visreward tune: trial {best.number}, the best of {states.count('COMPLETE')} "
        f"complete and {states.count('PRUNED')} pruned trials\n"
        f"of {algo} on {task} ({config['reward']} reward, {config['steps']} steps, engine "
        f"{config['engine']}, seed {config['seed']}).\n"
        f"Objective {best.value:.4f}: success {a.get('success', float('nan')):.3f} over the "
        f"last {config['last_points']} curve points of {config['eval_episodes']} episodes, "
        f"mean final measure {a.get('final_measure', float('nan')):.4g}.\n"
        f"Validate on seeds the tuning did not use before adopting it.\n"
        f"Command: {cmd}\n"
        f"visreward git {commit}"
    )
    return {task: entry}, comment


def importances(study: Any) -> dict[str, float]:
    """Optuna's parameter importances over the complete trials ({} with fewer than two, or
    when every trial drew the same values)."""
    optuna = optuna_module()
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if len(done) < 2:
        return {}
    try:
        imp = optuna.importance.get_param_importances(study)
    except (RuntimeError, ValueError, ZeroDivisionError):
        return {}
    return {k: round(float(v), 4) for k, v in imp.items()}


def plot_history(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for state, colour in (("complete", "tab:blue"), ("pruned", "tab:grey")):
        pts = [(r["trial"], r["objective"]) for r in rows
               if r["state"] == state and r["objective"] is not None]
        if pts:
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], c=colour, s=18, label=state)
    best, line = float("-inf"), []
    for r in rows:
        if r["state"] == "complete" and r["objective"] is not None:
            best = max(best, r["objective"])
        line.append(best if best > float("-inf") else None)
    xs = [r["trial"] for r, b in zip(rows, line, strict=True) if b is not None]
    if xs:
        ax.step(xs, [b for b in line if b is not None], where="post", c="tab:red",
                label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective (success + tie-break)")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def write_outputs(folder: Path) -> dict[str, Any]:
    """Write every output of the tuning in ``folder`` from its database; the summary."""
    study = open_study(folder)
    rows = trial_rows(study)
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)
    write_text_atomic(folder / "trials.csv", buf.getvalue())
    imp = importances(study)
    write_json_atomic(folder / "importance.json", imp)
    best = best_entry(study)
    if best is not None:
        entry, comment = best
        text = "".join(f"# {line}\n" for line in comment.splitlines())
        text += yaml.safe_dump(entry, sort_keys=False, default_flow_style=None)
        write_text_atomic(folder / "best.yaml", text)
    plot_history(rows, folder / "history.png")
    states = [r["state"] for r in rows]
    return {"folder": str(folder), "trials": len(rows),
            **{s: states.count(s) for s in ("complete", "pruned", "failed")},
            "best": None if best is None else best[0], "importance": imp}


def show(folder: str | Path) -> str:
    """The trials table, the best entry and the importances, as text (``--show``)."""
    folder = Path(folder)
    study = open_study(folder)
    rows = trial_rows(study)
    config = study.user_attrs.get("config", {})
    params = sorted({k for r in rows for k in r} - {"trial", "state", "objective", "success",
                                                     "final_measure", "steps", "wall_s",
                                                     "error", "entry"})
    head = ["trial", "state", "objective", "success", "final", "steps", "wall s", *params,
            "entry"]
    lines = [f"tuning of {config.get('algo')} on {config.get('task')} ({config.get('reward')}, "
             f"{config.get('steps')} steps, engine {config.get('engine')}): {len(rows)} trials "
             f"of {study.user_attrs.get('trials')}", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def cell(v: Any) -> str:
        if v is None or v == "":
            return "–"
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    for r in rows:
        vals = [r["trial"], r["state"], r["objective"], r["success"], r["final_measure"],
                r["steps"], r["wall_s"], *(r.get(p) for p in params), r["entry"]]
        lines.append("| " + " | ".join(cell(v) for v in vals) + " |")
    best = best_entry(study)
    if best is not None:
        entry, comment = best
        lines += ["", "best entry (best.yaml):", *(f"# {c}" for c in comment.splitlines()),
                  yaml.safe_dump(entry, sort_keys=False, default_flow_style=None).rstrip()]
    imp = importances(study)
    if imp:
        lines += ["", "importance (fANOVA): " + ", ".join(f"{k} {v:.2f}" for k, v in imp.items())]
    return "\n".join(lines)


def load_best(folder: str | Path) -> dict[str, Any]:
    """``best.yaml`` of a tuning folder as a mapping."""
    path = Path(folder) / "best.yaml"
    if not path.is_file():
        raise ConfigError(f"{str(path)!r} does not exist: no trial of that tuning completed")
    return dict(yaml.safe_load(path.read_text()) or {})


