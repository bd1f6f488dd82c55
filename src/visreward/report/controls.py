"""Does the reward matter? Each reward arm of a demonstration run against the controls
that share its recipe (:data:`visreward.agents.spec.CONTROLS` and the ``constant``
reward): a reward that does no better than ``constant`` (no signal) or ``bc-only`` (the
cloned actor, no RL) taught nothing that the demonstrations did not.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from visreward.report.stats import improvement, wilcoxon

BASELINES = ("constant", "bc-only")
"""The arms every reward arm is compared with (labels of :func:`arm_label`)."""


def arm_label(df: pd.DataFrame) -> pd.Series:
    """Each run's arm: ``reward[@arch][+control]``; a ``bc-only`` run, which reads no
    reward, is ``bc-only``."""
    def one(r: Any) -> str:
        if r.control == "bc-only":
            return "bc-only"
        name = f"{r.reward}@{r.reward_arch}" if r.reward_arch else str(r.reward)
        return f"{name}+{r.control}" if r.control else name

    return pd.Series([one(r) for r in df.itertuples(index=False)], index=df.index, dtype=str)


def _fmt(v: Any) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3g}"


def compare(runs: pd.DataFrame, a: str, b: str) -> dict[str, Any]:
    """Arm ``a`` against ``b`` over the runs of one task x algorithm x demonstration set,
    paired on seed: n, both mean success rates, the paired Wilcoxon test and rliable's
    probability that ``a`` improves on ``b`` (stratified bootstrap 95% CI; ``None`` with
    ``why`` when there is no pair)."""
    x = runs[runs.arm == a].set_index("seed").success_rate
    y = runs[runs.arm == b].set_index("seed").success_rate
    common = x.index.intersection(y.index)
    out = wilcoxon(x.loc[common].to_numpy(float), y.loc[common].to_numpy(float))
    out["poi"], out["why"] = None, ""
    if not len(common):
        out["why"] = "no seed has both arms"
        return out
    pair = runs[runs.seed.isin(common) & runs.arm.isin([a, b])]
    out["poi"] = improvement(pair, "arm", a, b, ["seed"])
    return out


def _row(where: str, g: pd.DataFrame, a: str, b: str, above: bool) -> str:
    """A table row comparing arm ``a`` with ``b`` in the runs ``g`` (:func:`compare`):
    ``where`` (task, algo, demonstrations), both arms, n, both means, p, the probability of
    improvement and its CI, with ``above``, whether its CI lies above 0.5, then the notes."""
    t = compare(g, a, b)
    poi = t["poi"]
    pp, ci = ("–", "–") if poi is None else (
        f"{poi['point']:.3f}", f"[{poi['ci_low']:.3f}, {poi['ci_high']:.3f}]")
    cells = [where, a, b, str(t["n"]), _pct(t["mean_a"]), _pct(t["mean_b"]), _fmt(t["p"]), pp,
             ci]
    if above:
        cells.append("yes" if poi is not None and poi["ci_low"] > 0.5 else "no")
    cells.append("; ".join(w for w in (t["warning"], t["why"]) if w))
    return "| " + " | ".join(cells) + " |"


def _group_rows(where: str, g: pd.DataFrame) -> list[str]:
    arms = [a for a in dict.fromkeys(g.arm) if a not in BASELINES and "+" not in a]
    return [_row(where, g, arm, base, above=True)
            for arm in arms for base in BASELINES if base in set(g.arm)]


def _pct(v: float | None) -> str:
    return "–" if v is None or np.isnan(v) else f"{100 * v:.1f}"


def demo_set(df: pd.DataFrame) -> pd.Series:
    """The demonstrations a run learned from: ``ratio R``, with ``x N`` episodes when
    limited."""
    def one(r: Any) -> str:
        n = r.demo_episodes
        tail = "" if n is None or (isinstance(n, float) and math.isnan(n)) else f" x {int(n)}"
        return f"ratio {r.demo_ratio:g}{tail}"

    return pd.Series([one(r) for r in df.itertuples(index=False)], index=df.index, dtype=str)


def controls_section(df: pd.DataFrame) -> list[str]:
    """The report's "does the reward matter" table, for the demonstration runs (ratio > 0)
    of every task x algorithm x demonstration set that holds a control; empty otherwise."""
    runs = df[df.demo_ratio > 0]
    if not len(runs):
        return []
    runs = runs.assign(arm=arm_label(runs), demos=demo_set(runs))
    if not set(runs.arm) & set(BASELINES) and not any(runs.control == "no-demo-batch"):
        return []
    lines = [
        "## Does the reward matter? Each reward against the controls",
        "",
        "Every reward arm learns with the same demonstrations and recipe as the controls "
        "beside it: `constant` is the same recipe rewarded -1 on every step (no signal), "
        "`bc-only` the recipe's cloned actor evaluated with no RL step. A reward taught "
        "the skill only where it beats both. Test success (%, mean over seeds); paired "
        "Wilcoxon test on seed; rliable's probability of improvement with its stratified "
        "bootstrap 95% CI (\"CI > 0.5\": its lower end lies above 0.5).",
        "",
        "| task | algo | demonstrations | reward | vs | n | mean reward | mean control | p | "
        "P(reward > control) | 95% CI | CI > 0.5 | note |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (task, algo, demos), g in runs.groupby(["task", "algo", "demos"], sort=False):
        lines += _group_rows(f"{task} | {algo} | {demos}", g)
    ablation = ablation_rows(df)
    if ablation:
        lines += [
            "",
            "With against without demonstrations in the learner, one change apart: the "
            "`no-demo-batch` arm keeps the recipe's levers (critic, cloned actor, "
            "`learning_starts`) and drops only the demonstration rows of the batch and the BC "
            "term.",
            "",
            "| task | algo | demonstrations | reward | vs | n | mean with | mean without | p | "
            "P(with > without) | 95% CI | note |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
            *ablation,
        ]
    return [*lines, ""]


def ablation_rows(df: pd.DataFrame) -> list[str]:
    """Each reward with demonstrations in the batch against its ``no-demo-batch`` arm (the
    one change), as rows of the controls table's columns."""
    runs = df[df.demo_ratio > 0]
    runs = runs.assign(arm=arm_label(runs), demos=demo_set(runs))
    rows = []
    for (task, algo, demos), g in runs.groupby(["task", "algo", "demos"], sort=False):
        for arm in [a for a in dict.fromkeys(g.arm) if a.endswith("+no-demo-batch")]:
            full = arm[: -len("+no-demo-batch")]
            if full in set(g.arm):
                rows.append(_row(f"{task} | {algo} | {demos}", g, full, arm, above=False))
    return rows
