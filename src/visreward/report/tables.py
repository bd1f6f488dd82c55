"""Gathering stored results into one table, and the report's tables (Markdown + LaTeX)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from visreward.io import atomic_path, read_json
from visreward.report.paper import (
    PAPER_ALGO_ORDER,
    PAPER_TABLE4,
    PAPER_TABLE5_TEST_MS,
    PAPER_TASK_ORDER,
)
from visreward.rewards import get_reward, reward_order

RESULT_COLUMNS = (
    "slug",
    "task",
    "algo",
    "reward",
    "seed",
    "steps",
    "success_rate",
    "mean_episode_length",
    "test_ms_per_step",
    "train_wall_s",
    "steps_per_s",
    "agreement",
    "exploitation_suspected",
    "classifier",
    "reward_arch",
    "refine",
    "labels_used",
    "demo_ratio",
    "skill_step",
    "skill_wall_s",
    "first_skill_step",
    "control",
    "demo_episodes",
)
"""``skill_step`` / ``skill_wall_s``: the run's time to skill (the environment step and wall
time from which its learning curve holds 80% success, agents.callbacks.time_to_skill; empty
when it never did); ``first_skill_step``: its first curve point at 80%, however lucky (the
older definition; a run stored before the change has only that one, in ``skill_step``).
``control``: the run's control arm (``bc-only``, ``no-demo-batch``) or empty;
``demo_episodes``: how many demonstration episodes it learned from when limited."""


def visual_mask(rewards: pd.Series) -> pd.Series:
    """Whether each reward name (the plain ``reward`` column, no ``@arch`` tag) is a visual
    reward, as the reward registry says (an unknown name raises, naming the closest)."""
    kinds = {name: get_reward(str(name)).visual for name in set(rewards)}
    return rewards.map(kinds).astype(bool)


def _arch_of(spec: dict[str, Any]) -> str:
    """The architecture of a visual run's classifier (``""`` for oracle runs): the study's
    tag, else the checkpoint's file name ``<task>-<arch>.pt`` less the task."""
    if spec.get("tag"):
        return str(spec["tag"])
    if not spec.get("classifier"):
        return ""
    stem, prefix = Path(spec["classifier"]).stem, f"{spec['task']}-"
    return stem[len(prefix):] if stem.startswith(prefix) else stem


def result_row(path: Path, runs: Path) -> dict[str, Any]:
    """One row of ``results.csv`` (:data:`RESULT_COLUMNS`) from the ``result.json`` at
    ``path``, a run of the study whose run folders are under ``runs``."""
    r = read_json(path)
    s, ev, tr = r["spec"], r["eval"], r["train"]
    health = tr.get("health") or {}
    return {
        "slug": r.get("slug") or path.parent.relative_to(runs).as_posix(),
        "task": s["task"],
        "algo": s["algo"],
        "reward": s["reward"],
        "seed": s["seed"],
        "steps": tr["steps"],
        "success_rate": ev["success_rate"],
        "mean_episode_length": ev["mean_episode_length"],
        "test_ms_per_step": ev["test_ms_per_step"],
        "train_wall_s": tr["wall_s"],
        "steps_per_s": tr["steps_per_s"],
        "agreement": health.get("agreement"),
        "exploitation_suspected": health.get("exploitation_suspected"),
        "classifier": Path(s["classifier"]).stem if s.get("classifier") else "",
        "reward_arch": _arch_of(s),
        "refine": s.get("refine", "off"),
        "labels_used": (tr.get("refine") or {}).get("labels_used", 0),
        "demo_ratio": float(s.get("demo_ratio", 0.0)),
        "skill_step": (tr.get("time_to_skill") or {}).get("step"),
        "skill_wall_s": (tr.get("time_to_skill") or {}).get("wall_s"),
        "first_skill_step": (tr.get("first_point_at_skill")
                             or tr.get("time_to_skill") or {}).get("step"),
        "control": s.get("control", ""),
        "demo_episodes": s.get("demo_episodes"),
    }


def gather_results(root: str | Path, paths: Iterable[Path] | None = None) -> pd.DataFrame:
    """The given ``result.json`` files (default: every ``runs/**/result.json``) into
    ``results.csv`` (written atomically). A study passes its current grid's results
    (``visreward.study.current_results``) so that renamed or stale runs stay out."""
    root = Path(root)
    if paths is None:
        paths = (root / "runs").glob("**/result.json")
    rows = [result_row(p, root / "runs") for p in sorted(paths)]
    df = pd.DataFrame(rows, columns=list(RESULT_COLUMNS))
    with atomic_path(root / "results.csv") as tmp:
        df.to_csv(tmp, index=False)
    return df


def study_order(df: pd.DataFrame, config: dict[str, Any] | None = None) -> pd.DataFrame:
    """Rows sorted as the paper's tables list them: tasks, then algorithms, in the study
    config's order (the paper's when the config names none), then reward and seed. Names
    outside the config follow in alphabetical order."""
    config = config or {}

    def rank(column: str, preferred: Iterable[str]) -> pd.Series:
        order = list(dict.fromkeys(preferred))
        order += sorted(set(df[column].astype(str)) - set(order))
        return df[column].astype(str).map({name: i for i, name in enumerate(order)})

    keys = pd.DataFrame(
        {
            "task": rank("task", config.get("tasks") or PAPER_TASK_ORDER),
            "algo": rank("algo", config.get("algorithms") or PAPER_ALGO_ORDER),
            "reward": df.reward.astype(str),
            "seed": df.seed,
        },
        index=df.index,
    )
    return df.loc[keys.sort_values(["task", "algo", "reward", "seed"], kind="stable").index]


def _ms(values: pd.Series, pct: bool = False) -> str:
    v = values.dropna().to_numpy(dtype=float)
    if v.size == 0:
        return "–"
    k = 100.0 if pct else 1.0
    if v.size == 1:
        return f"{k * v[0]:.1f}{'%' if pct else ''}"
    return f"{k * v.mean():.1f} ± {k * v.std(ddof=0):.1f}{'%' if pct else ''}"


def table4(df: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    """Success rate and mean episode length per task x algorithm x reward (mean ± std over
    seeds, paper value in brackets), then the paper's Avg. and Std. rows over cells."""
    rewards = [r for r in reward_order() if r in set(df.reward)]
    head = ["Task", "Agent"] + [f"{r} {c}" for r in rewards for c in ("success", "length")]
    rows = []
    cell_means: dict[str, list[tuple[float, float]]] = {r: [] for r in rewards}
    for (task, algo), g in df.groupby(["task", "algo"], sort=False):
        row = [str(task), str(algo).upper()]
        for r in rewards:
            gr = g[g.reward == r]
            ref = PAPER_TABLE4.get(str(task), {}).get(str(algo), {}).get(r)
            sr, ln = _ms(gr.success_rate, pct=True), _ms(gr.mean_episode_length)
            if ref is not None:
                sr, ln = f"{sr} [{ref[0]:.0f}%]", f"{ln} [{ref[1]:.1f}]"
            row += [sr, ln]
            if len(gr):
                cell_means[r].append((gr.success_rate.mean(), gr.mean_episode_length.mean()))
        rows.append(row)
    for label, fn in (("Avg.", np.mean), ("Std.", np.std)):
        row = [label, ""]
        for r in rewards:
            cm = np.array(cell_means[r]) if cell_means[r] else np.zeros((0, 2))
            row += [f"{100 * fn(cm[:, 0]):.1f}%", f"{fn(cm[:, 1]):.1f}"] if len(cm) else ["–", "–"]
        rows.append(row)
    return head, rows


def timing_spread(df: pd.DataFrame, limit: float = 1.5) -> list[str]:
    """Groups of runs that cost the same per step (one task and algorithm; oracle rewards
    together, visual rewards together) whose training speeds differ by more than ``limit``x:
    a sign that other jobs shared the machine, so their wall times say little."""
    out = []
    visual = visual_mask(df.reward)
    for (task, algo, vis), g in df.groupby(["task", "algo", visual], sort=False):
        sps = g.steps_per_s.dropna()
        if len(sps) > 1 and sps.min() > 0 and sps.max() / sps.min() > limit:
            kind = "visual" if vis else "oracle"
            out.append(f"{task} {str(algo).upper()} {kind}: {sps.min():.1f} to "
                       f"{sps.max():.1f} steps/s over {len(sps)} runs")
    return out


def table5(df: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    """Training wall time and test ms per step, oracle vs visual, and visual / oracle."""
    head = [
        "Task",
        "Agent",
        "train oracle [min]",
        "train visual [min]",
        "ratio",
        "test oracle [ms/step]",
        "test visual [ms/step]",
        "ratio",
        "paper test [ms/step]",
    ]
    rows = []
    visual = visual_mask(df.reward)
    for (task, algo), g in df.groupby(["task", "algo"], sort=False):
        o, v = g[~visual.loc[g.index]], g[visual.loc[g.index]]
        to, tv = o.train_wall_s.mean() / 60, v.train_wall_s.mean() / 60
        so, sv = o.test_ms_per_step.mean(), v.test_ms_per_step.mean()
        ref = PAPER_TABLE5_TEST_MS.get(str(task), {}).get(str(algo))
        rows.append(
            [
                str(task),
                str(algo).upper(),
                f"{to:.2f}",
                f"{tv:.2f}",
                f"{tv / to:.2f}" if to and tv == tv else "–",
                f"{so:.2f}",
                f"{sv:.2f}",
                f"{sv / so:.2f}" if so and sv == sv else "–",
                f"{ref[0]:.1f} / {ref[1]:.1f}" if ref else "–",
            ]
        )
    return head, rows


def markdown(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def latex(head: list[str], rows: list[list[str]], caption: str) -> str:
    def esc(s: str) -> str:
        return (
            s.replace("\\", "\\textbackslash{}")
            .replace("%", "\\%")
            .replace("_", "\\_")
            .replace("&", "\\&")
            .replace("±", "$\\pm$")
            .replace("#", "\\#")
        )

    cols = "|" + "c|" * len(head)
    body = [" & ".join(esc(h) for h in head) + " \\\\ \\hline"]
    body += [" & ".join(esc(c) for c in r) + " \\\\" for r in rows]
    return (
        "\\begin{table}[t]\n\\caption{" + esc(caption) + "}\n\\begin{center}\n"
        "\\begin{tabular}{"
        + cols
        + "}\n\\hline\n"
        + "\n".join(body)
        + "\n\\hline\n\\end{tabular}\n\\end{center}\n\\end{table}\n"
    )


def classifier_table(root: Path) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for p in sorted((root / "classifiers").glob("*.json")):
        m = read_json(p)
        out.setdefault(m["task"], {})[m["arch"]] = m
    return out
