"""Table 3 as one PNG grid: rows tasks, columns rewards, one line per algorithm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

REWARD_ORDER = ("dense", "sparse", "visual-dense", "visual-sparse", "visual-progress")


def load_curves(root: Path) -> pd.DataFrame:
    frames = []
    for p in sorted((root / "runs").glob("*/*/*/seed*/curve.csv")):
        seed_dir, reward_dir, algo_dir, task_dir = (
            p.parents[0],
            p.parents[1],
            p.parents[2],
            p.parents[3],
        )
        df = pd.read_csv(p)
        df["task"], df["algo"], df["reward"] = task_dir.name, algo_dir.name, reward_dir.name
        df["seed"] = int(seed_dir.name.removeprefix("seed"))
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def plot_curves(root: Path, out: Path) -> Path | None:
    """Mean oracle success rate over seeds with a min-max band, x = environment steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = load_curves(root)
    if df.empty:
        return None
    tasks = list(dict.fromkeys(df.task))
    rewards = [r for r in REWARD_ORDER if r in set(df.reward)]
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
            for algo, g in sub.groupby("algo"):
                piv = g.pivot_table(index="step", columns="seed", values="success_rate")
                x, y = piv.index.to_numpy(), piv.to_numpy(float)
                mean = np.nanmean(y, axis=1)
                ax.plot(x, mean, label=str(algo).upper())
                if y.shape[1] > 1:
                    ax.fill_between(x, np.nanmin(y, axis=1), np.nanmax(y, axis=1), alpha=0.2)
            ax.set_ylim(-0.05, 1.05)
            if i == 0:
                ax.set_title(reward)
            if j == 0:
                ax.set_ylabel(f"{task}\noracle success")
            if i == len(tasks) - 1:
                ax.set_xlabel("environment steps")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp, dpi=90)
    plt.close(fig)
    tmp.replace(out)
    return out
