"""A visual run's reward health: its agreement with the oracle on the visited states and
the flag that says the policy may be exploiting its classifier (read from the run
folder's ``health.csv`` and ``curve.csv``)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

FALSE_SUCCESS_LIMIT = 0.25
"""Share of visual "success" decisions that the oracle calls failures, past which (with the
learned reward rising) a run is flagged as exploiting its classifier."""

FALSE_SUCCESS_MIN_FRAMES = 0.01
"""...provided those false successes are at least this share of the interval's frames: a
policy that never succeeds and passes a false "success" 7 times in 5000 frames (every one
of its visual successes false, so a share of 100%) is not seeking that state."""


FALL_P_MAX = 0.01
"""Rule (a) counts a fall of the curve's oracle success from its peak only where a one-sided
Fisher's exact test on the two points' episode counts gives p below this. A curve point is
20 episodes by default, so a fall past 0.2 alone is within chance (5/20 against 0/20 is
p = 0.024, 12/20 against 7/20 p = 0.10), and the peak is the best of several points; 10/20
against 2/20 is p = 0.007."""


PROGRESS_RHO_MIN = 0.2
"""A run rewarded by the progress head is flagged when, with the learned reward rising, the
median over its intervals of the head's rank correlation with -measure on the visited
states is below this (the head does not rank nearer states higher where the policy goes).
The median, not the last interval: on Fetch the exploited run's rho was 0.027 / 0.155 /
0.069 / 0.261 per 5k steps, while its head's mean on visited frames rose from 0.05 to
0.13 with the policy ending 0.38 m from the goal (README, "Refining the progress head")."""


def fall_p(peak: float, last: float, episodes: int) -> float:
    """One-sided Fisher's exact p that success rates ``peak`` and ``last``, each measured on
    ``episodes`` episodes, come from one rate (small: the fall is real)."""
    from scipy.stats import fisher_exact

    hi, lo = round(peak * episodes), round(last * episodes)
    table = [[hi, episodes - hi], [lo, episodes - lo]]
    return float(fisher_exact(table, alternative="greater").pvalue)


def health_summary(run_dir: Path, curve_episodes: int | None = None) -> dict[str, Any]:
    """Agreement with the oracle overall, and an exploitation flag.

    A run is flagged when its learned (visual) reward rose while either (a) the oracle
    success rate fell by more than 0.2 after its peak, by more than chance at
    ``curve_episodes`` episodes per curve point (:data:`FALL_P_MAX`; None: any such fall
    counts), or (b) in the last interval more than
    ``FALSE_SUCCESS_LIMIT`` of the states the visual reward called successes were oracle
    failures and those were at least ``FALSE_SUCCESS_MIN_FRAMES`` of the interval's frames
    (the policy found states the classifier wrongly rewards, and keeps visiting them), or
    (c) the reward reads the progress head and the median of its intervals'
    ``progress_rho`` is below ``PROGRESS_RHO_MIN``.
    """
    health, curve = run_dir / "health.csv", run_dir / "curve.csv"
    if not health.exists():
        return {}
    rows = list(csv.DictReader(health.open()))
    tot = {k: sum(int(r[k]) for r in rows) for k in ("tp", "fp", "fn", "tn")}
    n = sum(tot.values())
    out: dict[str, Any] = {**tot, "agreement": (tot["tp"] + tot["tn"]) / n if n else None}
    crows = list(csv.DictReader(curve.open())) if curve.exists() else []
    reasons = []
    if len(rows) >= 2:
        rewards = [float(r["mean_visual_reward"]) for r in rows]
        rising = rewards[-1] > rewards[0]
        last = rows[-1]
        called = int(last["tp"]) + int(last["fp"])
        false_share = int(last["fp"]) / called if called else 0.0
        frames = called + int(last["fn"]) + int(last["tn"])
        false_frames = int(last["fp"]) / frames if frames else 0.0
        out["last_false_success_share"] = round(false_share, 4)
        out["last_false_success_frames"] = round(false_frames, 4)
        if (rising and false_share > FALSE_SUCCESS_LIMIT
                and false_frames >= FALSE_SUCCESS_MIN_FRAMES):
            reasons.append(f"{false_share:.0%} of the visual successes in the last interval "
                           f"were oracle failures")
        rhos = [float(r["progress_rho"]) for r in rows if r.get("progress_rho")]
        rhos = [x for x in rhos if x == x]  # nan: an interval with a constant head
        if rhos:
            rho = float(np.median(rhos))
            out["median_progress_rho"] = round(rho, 4)
            if rising and rho < PROGRESS_RHO_MIN:
                reasons.append(f"the progress head's rank correlation with -measure on the "
                               f"visited states was {rho:.2f} (median over the intervals; "
                               f"< {PROGRESS_RHO_MIN})")
        if len(crows) >= 2:
            sr = [float(r["success_rate"]) for r in crows]
            peak = max(range(len(sr)), key=lambda i: sr[i])
            step_peak = int(crows[peak]["step"])
            before = [float(r["mean_visual_reward"]) for r in rows
                      if int(r["step"]) <= step_peak]
            fell = sr[-1] < sr[peak] - 0.2 and (
                curve_episodes is None or fall_p(sr[peak], sr[-1], curve_episodes) < FALL_P_MAX)
            if fell and before and rewards[-1] > before[-1]:
                reasons.append(f"oracle success fell from {sr[peak]:.2f} to {sr[-1]:.2f} "
                               f"while the learned reward rose")
    out["exploitation_suspected"] = bool(reasons)
    out["exploitation_reasons"] = reasons
    return out
