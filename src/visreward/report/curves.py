"""Table 3 as one PNG grid: rows tasks, columns rewards, one line per algorithm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from visreward.io import atomic_path
from visreward.rewards import reward_order


def load_curves(root: Path, results: pd.DataFrame) -> pd.DataFrame:
    """The ``curve.csv`` of each run in ``results`` (rows of ``results.csv``: the report's
    runs, so out-of-grid runs and visual runs of other classifiers stay out)."""
    frames = []
    for row in results.itertuples(index=False):
        p = root / "runs" / str(row.slug) / "curve.csv"
        if not p.exists():
            continue
        df = pd.read_csv(p)
        df["task"], df["algo"], df["reward"], df["seed"] = row.task, row.algo, row.reward, row.seed
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def plot_curves(root: Path, out: Path, results: pd.DataFrame) -> Path | None:
    """Mean oracle success rate over seeds with a min-max band, x = environment steps.
    Rows (tasks) and lines (algorithms) keep the order of ``results``; an algorithm has one
    colour in every panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = load_curves(root, results)
    if df.empty:
        return None
    tasks = [t for t in dict.fromkeys(results.task) if t in set(df.task)]
    algos = [a for a in dict.fromkeys(results.algo) if a in set(df.algo)]
    colour = {a: f"C{i}" for i, a in enumerate(algos)}
    rewards = [r for r in reward_order() if r in set(df.reward)]
    fig, axes = plt.subplots(
        len(tasks),
        len(rewards),
        figsize=(3.2 * len(rewards), 2.6 * len(tasks)),
        squeeze=False,
        sharey=True,
    )
    for i, task in enumerate(tasks):
        for j, reward in enumerate(rewards):
            ax = axes[i][j]
            sub = df[(df.task == task) & (df.reward == reward)]
            for algo in algos:
                g = sub[sub.algo == algo]
                if g.empty:
                    continue
                piv = g.pivot_table(index="step", columns="seed", values="success_rate")
                x, y = piv.index.to_numpy(), piv.to_numpy(float)
                mean = np.nanmean(y, axis=1)
                ax.plot(x, mean, label=str(algo).upper(), color=colour[algo])
                if y.shape[1] > 1:
                    ax.fill_between(
                        x, np.nanmin(y, axis=1), np.nanmax(y, axis=1), alpha=0.2,
                        color=colour[algo],
                    )
            ax.set_ylim(-0.05, 1.05)
            if i == 0:
                ax.set_title(reward)
            if j == 0:
                ax.set_ylabel(f"{task}\noracle success")
            if i == len(tasks) - 1:
                ax.set_xlabel("environment steps")
            ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], color=colour[a], label=a.upper()) for a in algos]
    axes[0][0].legend(handles=handles, fontsize=8)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)
    return out
