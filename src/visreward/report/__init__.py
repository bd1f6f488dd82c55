"""The study report: Tables 2 to 5 of the paper (as typeset), statistics, reward health.

Reads stored results only (``results.csv``, classifier scores, curves); computes nothing
that training did not store.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd

from visreward.io import read_json, write_text_atomic
from visreward.report.controls import arm_label, controls_section
from visreward.report.curves import plot_curves
from visreward.report.stats import (
    REWARD_PAIRS,
    improvement,
    paired,
    reward_tests,
    rliable_estimates,
    wilcoxon,
)
from visreward.report.tables import (
    classifier_table,
    gather_results,
    latex,
    markdown,
    study_order,
    table4,
    table5,
    timing_spread,
    visual_mask,
)

__all__ = ["gather_results", "write_report"]


def _p(v: Any) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3g}"


NO_MATRIX = "– (runs missing for a full matrix)"
"""In place of a probability of improvement that rliable cannot give: it needs, for both
sides, runs with a result on every task (a full runs x tasks matrix; rliable and
:mod:`visreward.report.stats` raise nothing without one, they leave the figure out)."""
def _poi_notes(df: pd.DataFrame, est: dict[str, Any]) -> list[str]:
    """A line for each of :data:`REWARD_PAIRS` whose rewards the study trained but whose
    probability of improvement is missing, naming the two matrices' sizes."""
    iqm, poi = est.get("iqm", {}), est.get("probability_of_improvement", {})
    present = set(df.reward)

    def size(reward: str) -> str:
        v = iqm.get(reward)
        return "none" if v is None else f"{v['runs']} x {v['tasks']}"

    return [f"P({a} > {b}): {NO_MATRIX}: runs x tasks with a result on every task, "
            f"{a} {size(a)}, {b} {size(b)}"
            for a, b in REWARD_PAIRS if {a, b} <= present and f"P({a} > {b})" not in poi]


def _stats_section(df: pd.DataFrame) -> list[str]:
    lines = [
        "## Statistics",
        "",
        "Paired Wilcoxon signed-rank tests (scipy), pairs matched on "
        "(task, algorithm, seed) for rewards and (task, reward, seed) for algorithms.",
        "",
        "| comparison | subset | n | mean A | mean B | p | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for t in reward_tests(df):
        lines.append(
            f"| {t['comparison']} | {t['subset']} | {t['n']} | {_p(t['mean_a'])} | "
            f"{_p(t['mean_b'])} | {_p(t['p'])} | {t['warning']} |"
        )
    lines += [
        "",
        "Paper: dense vs sparse p = 1e-4 (with PPO), 6e-7 (without); visual dense vs "
        "visual sparse p = 4e-4 (with), 0.016 (without); DDPG vs TD3 p = 0.236, DDPG vs "
        "SAC p = 0.182.",
        "",
    ]
    est = rliable_estimates(df)  # {} when no reward has a full (runs x tasks) matrix
    if not est and len(df):
        lines.append(f"rliable estimates: {NO_MATRIX}: no reward has runs with a result on "
                     f"every task")
    if est:
        lines += [
            "IQM of success rate per reward (rliable, stratified bootstrap 95% CI over runs "
            "within each task; a run is one algorithm and seed with a result on every task):",
            "",
            "| reward | IQM | 95% CI | runs x tasks |",
            "|---|---|---|---|",
        ]
        for k, v in est["iqm"].items():
            lines.append(
                f"| {k} | {v['point']:.3f} | [{v['ci_low']:.3f}, {v['ci_high']:.3f}] | "
                f"{v['runs']} x {v['tasks']} |"
            )
        if est["probability_of_improvement"]:
            lines += ["", "| probability of improvement | point | 95% CI |", "|---|---|---|"]
            for k, v in est["probability_of_improvement"].items():
                lines.append(
                    f"| {k} | {v['point']:.3f} | [{v['ci_low']:.3f}, {v['ci_high']:.3f}] |"
                )
    notes = _poi_notes(df, est)
    return [*lines, *(["", *notes] if notes else []), ""]


def _health_section(df: pd.DataFrame) -> list[str]:
    vis = df[visual_mask(df.reward)]
    if vis.empty:
        return []
    lines = [
        "## Reward health of the visual runs",
        "",
        "Agreement of the visual reward's success decision (P at or above the classifier's "
        "threshold) with the oracle's on the states each policy visited during training; a "
        "flag marks a run whose learned reward rose while its oracle success fell (the "
        "classifier being exploited).",
        "",
        "| run | agreement | exploitation suspected |",
        "|---|---|---|",
    ]
    for _, r in vis.iterrows():
        lines.append(
            f"| {r.slug} | {_p(r.agreement)} | "
            f"{'YES' if r.exploitation_suspected is True else 'no'} |"
        )
    return [*lines, ""]


def _refine_section(df: pd.DataFrame) -> list[str]:
    """Refinement modes compared (visreward.refine): the same visual runs with the
    classifier fixed (``off``, the paper's) and refined during RL."""
    modes = [m for m in ("off", "vice", "query") if m in set(df.refine)]
    modes += sorted(set(df.refine) - set(modes))
    if modes == ["off"] or len(modes) < 2:
        return []
    vis = df[visual_mask(df.reward)]
    lines = [
        "## Refinement: the classifier fixed (off, the paper's) or learning during RL",
        "",
        "Per task, algorithm and visual reward: oracle success (%, mean ± std over seeds), "
        "visual/oracle agreement on the visited states (mean), exploitation flags, labels "
        "asked for (mean, max) and training steps/s. `dense` is the oracle's reward at the "
        "same budget.",
        "",
        "| task | algo | reward | refine | success % | agreement | flags | labels | steps/s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (task, algo), g in df.groupby(["task", "algo"], sort=False):
        dense = g[g.reward == "dense"]
        if len(dense):
            v = 100 * dense.success_rate
            lines.append(f"| {task} | {algo} | dense | – | {v.mean():.1f} ± {v.std(ddof=0):.1f} "
                         f"| – | – | – | {dense.steps_per_s.mean():.0f} |")
        gv = vis[(vis.task == task) & (vis.algo == algo)]
        for (reward, arch), h in gv.groupby(["reward", "reward_arch"]):
            for m in modes:
                r = h[h.refine == m]
                if not len(r):
                    continue
                v = 100 * r.success_rate
                flags = int((r.exploitation_suspected == True).sum())  # noqa: E712
                labels = r.labels_used.fillna(0)
                lines.append(
                    f"| {task} | {algo} | {reward}@{arch} | {m} | {v.mean():.1f} ± "
                    f"{v.std(ddof=0):.1f} | {_p(r.agreement.mean())} | {flags}/{len(r)} | "
                    f"{labels.mean():.0f}, {labels.max():.0f} | {r.steps_per_s.mean():.0f} |"
                )
    lines += [
        "",
        "Each mode against `off`: paired Wilcoxon test on (task, algorithm, reward, "
        "classifier, seed), and rliable's probability of improvement (stratified bootstrap "
        "95% CI):",
        "",
        "| mode vs off | n | mean mode | mean off | p | P(mode > off) | 95% CI | note |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in modes:
        if m != "off":
            lines.append(f"| {m} | {_paired_cells(vis, 'refine', m, 'off')} |")
    return [*lines, ""]


PAIR_KEYS = ("task", "algo", "reward", "reward_arch", "seed")
"""What pairs two runs of a comparison: everything but the compared column."""


def _paired_cells(df: pd.DataFrame, column: str, a: Any, b: Any) -> str:
    """Table cells comparing the runs with ``column == a`` against those with ``b``, paired
    on :data:`PAIR_KEYS`: n, both means, the Wilcoxon p, rliable's probability that ``a``
    improves on ``b`` with its 95% CI, and the small-n note."""
    x, y = paired(df, column, a, b, "success_rate", PAIR_KEYS)
    t = wilcoxon(x, y)
    poi = improvement(df, column, a, b, [k for k in PAIR_KEYS if k != "task"])
    pp, ci = (NO_MATRIX, "–") if poi is None else (  # None: no full matrix of pairs
        f"{poi['point']:.3f}", f"[{poi['ci_low']:.3f}, {poi['ci_high']:.3f}]")
    return (f"{t['n']} | {_p(t['mean_a'])} | {_p(t['mean_b'])} | {_p(t['p'])} | {pp} | "
            f"{ci} | {t['warning']}")


def _skill(r: pd.DataFrame) -> str:
    """Runs that reached 80% on their learning curve, and their median time to it."""
    hit = r.dropna(subset=["skill_step"])
    if not len(hit):
        return f"0/{len(r)}"
    return (f"{len(hit)}/{len(r)}: {hit.skill_step.median():.0f} steps, "
            f"{hit.skill_wall_s.median() / 60:.1f} min")


def _demos_section(root: Path, df: pd.DataFrame) -> list[str]:
    """Demonstrations in the learner (visreward.agents.demo_buffer): each reward trained
    without (ratio 0, the paper's) and with demonstration transitions in every batch."""
    ratios = sorted(set(df.demo_ratio))
    if not (df.demo_ratio > 0).any():
        return []
    arms = df.assign(algo=[(f"{a}+demos{r:g}" if r else a) + (f"+{c}" if c else "")
                           for a, r, c in zip(df.algo, df.demo_ratio, df.control, strict=True)])
    curves = plot_curves(root, root / "curves-demos.png", arms)
    lines = [
        "## Demonstrations in the learner: each batch's share of demonstration transitions",
        "",
        *(["![learning curves with and without demonstrations](curves-demos.png)", "",
           "Oracle success on the learning curve, mean over seeds (band: lowest to highest "
           "seed), one line per algorithm and demonstration ratio.", ""]
          if curves is not None else []),
        "Per task, algorithm and reward: oracle success on the test episodes (%, mean ± std "
        "over seeds); time to skill, the runs whose learning curve reached 80% success and "
        "the median step and training wall time (minutes, curve evaluations included) of "
        "their first such point; visual/oracle agreement on the visited states (mean) and "
        "exploitation flags; training steps/s.",
        "",
        "| task | algo | reward | demo ratio | success % | time to 80% | agreement | flags "
        "| steps/s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    label = arm_label(df) + df.demo_episodes.map(lambda n: "" if pd.isna(n) else f" x {int(n)}")
    for (task, algo, reward), g in df.assign(label=label).groupby(
            ["task", "algo", "label"], sort=False):
        for ratio in ratios:
            r = g[g.demo_ratio == ratio]
            if not len(r):
                continue
            v = 100 * r.success_rate
            vis = r.agreement.notna().any()
            flags = int((r.exploitation_suspected == True).sum())  # noqa: E712
            lines.append(
                f"| {task} | {algo} | {reward} | {ratio:g} | {v.mean():.1f} ± "
                f"{v.std(ddof=0):.1f} | {_skill(r)} | "
                f"{_p(r.agreement.mean()) if vis else '–'} | "
                f"{f'{flags}/{len(r)}' if vis else '–'} | {r.steps_per_s.mean():.0f} |")
    lines += [
        "",
        "Each ratio against 0, per reward: paired Wilcoxon test on (task, algorithm, "
        "classifier, seed), and rliable's probability of improvement (stratified bootstrap "
        "95% CI):",
        "",
        "| reward | ratio vs 0 | n | mean with | mean without | p | P(with > without) | "
        "95% CI | note |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    plain = df[(df.control == "") & df.demo_episodes.isna()]  # the controls: their section
    for reward, g in plain.groupby("reward", sort=False):
        for ratio in sorted(set(g.demo_ratio) - {0.0}):  # rewards trained with demos
            lines.append(f"| {reward} | {ratio:g} | "
                         f"{_paired_cells(g, 'demo_ratio', ratio, 0.0)} |")
    return [*lines, ""]


def _differences(df: pd.DataFrame) -> list[str]:
    from visreward.report.paper import PAPER_TABLE4

    out = []
    for (task, algo, reward), g in df.groupby(["task", "algo", "reward"]):
        ref = PAPER_TABLE4.get(str(task), {}).get(str(algo), {}).get(str(reward))
        if ref is None:
            continue
        ours = 100 * g.success_rate.mean()
        if abs(ours - ref[0]) >= 20:
            out.append(
                f"- {task}/{algo}/{reward}: ours {ours:.0f}% vs paper {ref[0]:.0f}% "
                f"(our budget: {int(g.steps.mean())} steps; the paper's: "
                f"{'2M' if task == 'pendulum' else '10M'})"
            )
    if not out:
        return []
    return ["## Where we differ from the paper (|difference| >= 20 points)", "", *out, ""]


def primary_arch(df: pd.DataFrame, config: dict[str, Any]) -> str:
    """The reward classifier of Tables 4 and 5: the config's first ``reward_classifiers``,
    else the architecture most visual runs used."""
    archs = config.get("reward_classifiers") or []
    if archs:
        return str(archs[0])
    vis = df[visual_mask(df.reward)].reward_arch.dropna()
    return str(vis.mode().iloc[0]) if len(vis) else ""


def _downstream_section(df: pd.DataFrame, primary: str) -> list[str]:
    """CNN vs T-CNN (or any two architectures) as the reward of the same visual runs."""
    vis = df[visual_mask(df.reward)].copy()
    archs = sorted(set(vis.reward_arch.dropna()) - {""}, key=lambda a: (a != primary, a))
    head = ["## CNN vs T-CNN downstream", ""]
    if len(archs) < 2:
        return [
            *head,
            f"Only {archs[0] if archs else 'one classifier'} rewarded agents in this study; "
            "list two architectures in `reward_classifiers` for this comparison.",
            "",
        ]
    lines = [
        *head,
        "Oracle success rate (%) of the same visual runs rewarded by each classifier "
        "(mean ± std over seeds and algorithms).",
        "",
        "| task | reward | " + " | ".join(archs) + " |",
        "|---|---|" + "---|" * len(archs),
    ]
    for (task, reward), g in vis.groupby(["task", "reward"]):
        cells = []
        for a in archs:
            v = 100 * g[g.reward_arch == a].success_rate
            cells.append(f"{v.mean():.1f} ± {v.std(ddof=0):.1f}" if len(v) else "–")
        lines.append(f"| {task} | {reward} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Paired Wilcoxon tests, pairs matched on (task, algorithm, reward, seed):",
        "",
        "| A vs B | n | mean A | mean B | p | note |",
        "|---|---|---|---|---|---|",
    ]
    for other in archs[1:]:
        x, y = paired(
            vis, "reward_arch", primary, other, "success_rate", ("task", "algo", "reward", "seed")
        )
        t = wilcoxon(x, y)
        lines.append(
            f"| {primary} vs {other} | {t['n']} | {_p(t['mean_a'])} | {_p(t['mean_b'])} | "
            f"{_p(t['p'])} | {t['warning']} |"
        )
    return [*lines, ""]


def _with_columns(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the columns that older ``results.csv`` files lack, at their defaults."""
    if "reward_arch" not in df:
        df["reward_arch"] = ""
    df["reward_arch"] = df.reward_arch.fillna("").astype(str)
    if "refine" not in df:  # a results.csv written before refinement existed
        df["refine"] = "off"
    df["refine"] = df.refine.fillna("off").astype(str)
    if "labels_used" not in df:
        df["labels_used"] = 0
    for col in ("demo_ratio", "skill_step", "skill_wall_s", "first_skill_step",
                "demo_episodes"):
        if col not in df:
            df[col] = 0.0 if col == "demo_ratio" else float("nan")
    df["demo_ratio"] = df.demo_ratio.fillna(0.0).astype(float)
    if "control" not in df:
        df["control"] = ""
    df["control"] = df.control.fillna("").astype(str)
    if "slug" not in df:  # a results.csv written before it had the column
        from visreward.agents.spec import run_slug

        df["slug"] = [run_slug(r.task, r.algo, r.reward, r.seed, tag=r.reward_arch,
                               refine=r.refine, demo_ratio=r.demo_ratio)
                      for r in df.itertuples(index=False)]
    return df


def _curves_section(root: Path, df: pd.DataFrame, primary: str, visual: Any) -> list[str]:
    if plot_curves(root, root / "curves.png", df) is None:
        return []
    return [
        "## Table 3: learning curves (oracle success rate)",
        "",
        "![learning curves](curves.png)",
        "",
        "Mean over seeds, band from the lowest to the highest seed; visual runs rewarded "
        f"by `{primary}`." if visual.any() else "Mean over seeds, band from the lowest to "
        "the highest seed.",
        "",
    ]


def _tables_4_and_5(root: Path, df: pd.DataFrame, primary: str, visual: Any) -> list[str]:
    """Tables 4 and 5 (Markdown here, LaTeX under ``tables/``) and the timing warning."""
    lines: list[str] = []
    if visual.any():
        lines += [f"Tables 4 and 5 and the statistics use the visual runs rewarded by "
                  f"`{primary}`; the others appear in the CNN vs T-CNN section.", ""]
    h4, r4 = table4(df)
    lines += ["## Table 4: success rate and mean episode length (mean ± std over seeds)", "",
              markdown(h4, r4)]
    write_text_atomic(root / "tables" / "table4.tex", latex(h4, r4, "Performance of DRL agents"))
    h5, r5 = table5(df)
    lines += ["## Table 5: training and test times, oracle vs visual", "", markdown(h5, r5)]
    spread = timing_spread(df)
    if spread:
        lines += [
            "**Timing warning.** Runs of the same cost per step trained at speeds more "
            "than 1.5x apart, so other jobs shared the machine and these wall times (and "
            "their ratios) are not a measurement of the reward's cost; "
            "`benchmarks/throughput.py` measures it side by side:",
            "",
            *[f"- {line}" for line in spread],
            "",
        ]
    write_text_atomic(root / "tables" / "table5.tex", latex(h5, r5, "Training and test times"))
    return lines


def write_report(root: str | Path) -> Path:
    """Write ``report.md``, ``tables/*.tex`` and ``curves.png`` under the study folder."""
    from visreward.report.table2 import table2_markdown

    root = Path(root)
    df = (
        pd.read_csv(root / "results.csv")
        if (root / "results.csv").exists()
        else gather_results(root)
    )
    (root / "tables").mkdir(exist_ok=True)
    meta = read_json(root / "study.json") if (root / "study.json").exists() else {}
    lines = [
        f"# visreward study report: {meta.get('config', {}).get('name', root.name)}",
        "",
        f"git commit {meta.get('git_commit', '?')}; {len(df)} finished runs. Numbers in "
        "brackets are the paper's (2M / 10M steps, 1000 test episodes): a reference to "
        "compare with, not a target.",
        "",
    ]
    clf = classifier_table(root)
    if clf:
        lines += ["## Table 2: success classifiers on the test demonstrations", "",
                  table2_markdown(clf)]
    df = study_order(_with_columns(df), meta.get("config", {}))
    primary = primary_arch(df, meta.get("config", {}))
    everything = df
    # the paper's system; refinement and demonstrations in the learner have their sections
    df = df[(df.refine == "off") & (df.demo_ratio == 0)]
    visual = visual_mask(df.reward)
    df = df[~visual | (df.reward_arch == primary) | (df.reward_arch == "")]
    lines += _curves_section(root, df, primary, visual)
    if len(df):
        lines += _tables_4_and_5(root, df, primary, visual)
        lines += _stats_section(df) + _health_section(everything) + _differences(df)
        paper_demos = everything[everything.demo_ratio == 0]
        lines += _downstream_section(paper_demos[paper_demos.refine == "off"], primary)
        lines += _refine_section(paper_demos)
    else:  # a study of demonstration runs only
        lines += _health_section(everything)
    unrefined = everything[everything.refine == "off"]
    lines += _demos_section(root, unrefined) + controls_section(unrefined)
    write_text_atomic(root / "report.md", "\n".join(lines))
    return root / "report.md"
