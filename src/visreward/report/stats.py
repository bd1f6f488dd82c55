"""Statistics of a study through scipy (paired Wilcoxon) and rliable (IQM, intervals)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

REWARD_PAIRS = (("dense", "sparse"), ("visual-dense", "visual-sparse"), ("dense", "visual-dense"))
"""The paper's reward comparisons: the Wilcoxon tests of :func:`reward_tests` and the
probabilities of improvement of :func:`rliable_estimates`."""
MIN_N_WILCOXON = 6
"""With fewer than 6 pairs, an exact two-sided Wilcoxon test cannot reach p < 0.05."""
MAX_N_SIGN_FLIPS = 13
"""scipy's ``wilcoxon`` (method ``auto``) runs an exact permutation test over all 2^n sign
flips when the differences hold ties or zeros and n <= 13 (2^13 < its 9999 resamples)."""


def paired(
    df: pd.DataFrame, column: str, a: Any, b: Any, by: str, keys: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Success rates of ``a`` and ``b`` (values of ``column``) paired on ``keys``."""
    left = df[df[column] == a].set_index(list(keys))[by]
    right = df[df[column] == b].set_index(list(keys))[by]
    common = left.index.intersection(right.index)
    return left.loc[common].to_numpy(float), right.loc[common].to_numpy(float)


def wilcoxon(x: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """Paired two-sided Wilcoxon signed-rank test, with n and a small-n warning."""
    n = len(x)
    out: dict[str, Any] = {
        "n": n,
        "mean_a": float(np.mean(x)) if n else None,
        "mean_b": float(np.mean(y)) if n else None,
        "p": None,
        "statistic": None,
        "warning": "",
    }
    if n == 0:
        out["warning"] = "no pairs"
        return out
    if np.allclose(x, y):
        out["warning"] = "all pairs equal: the test is undefined"
        return out
    d = np.asarray(x, float) - np.asarray(y, float)
    if n <= MAX_N_SIGN_FLIPS and _ties_or_zeros(d):
        out["p"], out["statistic"] = _sign_flip_test(d)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = stats.wilcoxon(x, y)
        out["p"], out["statistic"] = float(res.pvalue), float(res.statistic)
    if n < MIN_N_WILCOXON:
        out["warning"] = f"n={n} < {MIN_N_WILCOXON}: cannot reach p < 0.05"
    return out


def _ties_or_zeros(d: np.ndarray) -> bool:
    """Whether scipy's ``wilcoxon`` leaves its exact null distribution for ``d``: a zero
    difference, or two equal |differences|."""
    nonzero = np.abs(d[d != 0])
    return len(nonzero) < len(d) or len(np.unique(nonzero)) < len(nonzero)


def _sign_flip_test(d: np.ndarray) -> tuple[float, float]:
    """``(p, statistic)`` of scipy's ``wilcoxon`` where it runs its exact permutation test
    (:data:`MAX_N_SIGN_FLIPS`), to the last bit, in one array: the signed-rank sum R+ of
    the non-zero differences against its value under each of their 2^m sign patterns (a
    zero's flip leaves R+ as it is, so scipy's 2^n patterns hold each of these 2^(n-m)
    times), two-sided with scipy's tolerance for equal values; the statistic min(R+, R-).
    scipy evaluates R+ pattern by pattern in Python: seconds for n = 12, here microseconds."""
    nonzero = d[d != 0]
    ranks = stats.rankdata(np.abs(nonzero))
    observed = float(ranks[nonzero > 0].sum())
    m = len(nonzero)
    positive = (np.arange(2 ** m)[:, None] >> np.arange(m)) & 1
    null = positive @ ranks
    gamma = abs(np.finfo(float).eps * 100 * observed)
    less = np.count_nonzero(null <= observed + gamma) / 2 ** m
    greater = np.count_nonzero(null >= observed - gamma) / 2 ** m
    p = float(np.clip(min(less, greater) * 2, 0.0, 1.0))
    return p, min(observed, float(ranks[nonzero < 0].sum()))


def reward_tests(df: pd.DataFrame) -> list[dict[str, Any]]:
    """The paper's comparisons: dense vs sparse and visual dense vs visual sparse (with and
    without PPO), paired on (task, algorithm, seed); algorithm ranking paired on (task,
    reward, seed)."""
    out = []
    for a, b in REWARD_PAIRS:
        for label, sub in (("with PPO", df), ("without PPO", df[df.algo != "ppo"])):
            x, y = paired(sub, "reward", a, b, "success_rate", ("task", "algo", "seed"))
            out.append({"comparison": f"{a} vs {b}", "subset": label, **wilcoxon(x, y)})
    for a, b in (("ddpg", "td3"), ("ddpg", "sac"), ("sac", "td3")):
        x, y = paired(df, "algo", a, b, "success_rate", ("task", "reward", "seed"))
        out.append({"comparison": f"{a} vs {b}", "subset": "all rewards", **wilcoxon(x, y)})
    return out


def iqm(scores: np.ndarray) -> np.ndarray:
    """rliable's ``aggregate_iqm`` (scipy's ``trim_mean(scores, 0.25, axis=None)``) as one
    entry, computed as scipy does (the same partition, then the mean of the middle half: the
    same float, tested) without scipy's argument handling on each of the bootstrap's
    thousands of calls."""
    a = np.asarray(scores, dtype=float).ravel()
    low = int(0.25 * a.size)
    part = np.partition(a, (low, a.size - low - 1))
    return np.array([np.mean(part[low:a.size - low])])


def probability_of_improvement(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """rliable's ``probability_of_improvement``: per task (column), the share of pairs of
    runs where X beats Y, ties counting half (its Mann-Whitney U over n_x n_y), or 0.5 where
    the two columns are equal; averaged over the tasks. Counted pair by pair instead of
    through scipy's ``mannwhitneyu`` (ranks with ties averaged give the same U, exactly:
    tested), about 100 times faster inside the bootstrap."""
    probs = []
    for task in range(scores_x.shape[1]):
        x, y = scores_x[:, task], scores_y[:, task]
        if np.array_equal(x, y):
            probs.append(0.5)
            continue
        wins = np.count_nonzero(x[:, None] > y[None, :])
        ties = np.count_nonzero(x[:, None] == y[None, :])
        probs.append((wins + 0.5 * ties) / (len(x) * len(y)))
    return float(np.mean(probs))


def rliable_estimates(df: pd.DataFrame, reps: int = 2000, seed: int = 0) -> dict[str, Any]:
    """IQM of success rate per reward with stratified-bootstrap 95% CIs, and probabilities
    of improvement, via rliable. Score matrices are (runs = algorithm x seed, tasks)."""
    from rliable import library as rly

    tasks = sorted(set(df.task))
    scores: dict[str, np.ndarray] = {}
    for reward, g in df.groupby("reward"):
        piv = g.pivot_table(index=["algo", "seed"], columns="task", values="success_rate")
        piv = piv.reindex(columns=tasks).dropna()
        if len(piv):
            scores[str(reward)] = piv.to_numpy(float)
    if not scores:
        return {}
    np.random.seed(seed)
    scored = {k: v for k, v in scores.items() if v.shape[0] >= 1}
    point, ci = rly.get_interval_estimates(scored, iqm, reps=reps)
    out: dict[str, Any] = {
        "iqm": {
            k: {
                "point": float(point[k][0]),
                "ci_low": float(ci[k][0][0]),
                "ci_high": float(ci[k][1][0]),
                "runs": int(scores[k].shape[0]),
                "tasks": int(scores[k].shape[1]),
            }
            for k in point
        }
    }
    poi = {}
    for a, b in REWARD_PAIRS:
        if a in scores and b in scores and scores[a].shape == scores[b].shape:
            pairs = {f"{a},{b}": (scores[a], scores[b])}
            p, c = rly.get_interval_estimates(
                pairs, probability_of_improvement, reps=min(reps, 1000)
            )
            k = f"{a},{b}"
            poi[f"P({a} > {b})"] = {
                "point": float(np.ravel(p[k])[0]),
                "ci_low": float(np.ravel(c[k][0])[0]),
                "ci_high": float(np.ravel(c[k][1])[0]),
            }
    out["probability_of_improvement"] = poi
    return out


def improvement(df: pd.DataFrame, column: str, a_value: Any, b_value: Any, keys: list[str],
                reps: int = 1000, seed: int = 0) -> dict[str, Any] | None:
    """rliable's probability that the runs with ``column == a_value`` improve on those with
    ``b_value`` in success (stratified bootstrap 95% CI), paired on ``keys``, one task
    column per task; ``None`` without a full pair on every task."""
    from rliable import library as rly

    mats = []
    for m in (a_value, b_value):
        g = df[df[column] == m]
        piv = g.pivot_table(index=keys, columns="task", values="success_rate")
        mats.append(piv)
    common = mats[0].index.intersection(mats[1].index)
    tasks = sorted(set(mats[0].columns) & set(mats[1].columns))
    if not len(common) or not tasks:
        return None
    a = mats[0].loc[common, tasks].dropna()
    b = mats[1].loc[a.index, tasks].dropna()
    a = a.loc[b.index]
    if not len(a):
        return None
    np.random.seed(seed)
    pairs = {"x": (a.to_numpy(float), b.to_numpy(float))}
    p, c = rly.get_interval_estimates(pairs, probability_of_improvement, reps=reps)
    return {"point": float(np.ravel(p["x"])[0]), "ci_low": float(np.ravel(c["x"][0])[0]),
            "ci_high": float(np.ravel(c["x"][1])[0]), "runs": len(a),
            "tasks": len(tasks)}
