"""How a classifier's outputs grade held-out frames by their distance to the goal.

    .venv/bin/python experiments/held_out_grading.py --classifier C.pt --data held.h5

``--data``: recorded episodes the classifier was not trained on, with the simulator's
measures (e.g. ``visreward demos collect --task fetch-reach-goal --seed 2000 --episodes 1
--random 10 --wander 10 --slow 10 --out held.h5``). For the failure frames, prints the
Spearman rank correlation with -measure of P, of its log-odds and (a T-CNN) of the progress
head, over all of them and over the random and wander episodes' alone, and each score's
mean per band of the measure (metres or radians). A reward made from a score can only
teach an approach where the score rises band by band; ``visual-logit`` clips the centred
log-odds at -10 (P about 4.5e-5), so where a band's mean is below that, that reward is flat.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
from scipy.stats import spearmanr

from visreward.classifiers import SuccessClassifier
from visreward.demos.dataset import load_dataset
from visreward.rewards.base import _logit  # visual-logit's log-odds, same clipping

BANDS = (0.0, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32, np.inf)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--classifier", required=True)
    p.add_argument("--data", required=True, help="held-out episodes (.h5) with measures")
    args = p.parse_args()
    clf = SuccessClassifier.load(args.classifier)
    ds = load_dataset(args.data)
    if any(e.measures is None for e in ds.episodes):
        raise SystemExit(f"{args.data}: every episode needs the simulator's measures")
    frames = np.concatenate([e.frames for e in ds.episodes])
    measure = np.concatenate([e.measures for e in ds.episodes])  # type: ignore[misc]
    success = np.concatenate([e.success for e in ds.episodes])
    kind = np.concatenate([[e.kind] * len(e.frames) for e in ds.episodes])
    prob, prog = clf.predict_heads(frames)
    scores = {"P": prob, "log-odds of P": _logit(prob)}
    if prog is not None:
        scores["progress head"] = prog
    fail = ~success
    wide = fail & np.isin(kind, ["random", "wander"])
    names = [f"{a:g}-{b:g}" for a, b in itertools.pairwise(BANDS)]
    print(f"{args.data}: {len(frames)} frames, {int(fail.sum())} failures")
    print("| score | rho, failures | rho, random + wander failures | mean per band "
          + " / ".join(names) + " |")
    print("|---|---|---|---|")
    for name, s in scores.items():
        r_all = spearmanr(s[fail], -measure[fail])[0]
        r_wide = spearmanr(s[wide], -measure[wide])[0] if wide.sum() > 2 else float("nan")
        per = []
        for a, b in itertools.pairwise(BANDS):
            m = fail & (measure >= a) & (measure < b)
            per.append(f"{s[m].mean():.3g} ({int(m.sum())})" if m.any() else "-")
        print(f"| {name} | {r_all:.3f} | {r_wide:.3f} | {' / '.join(per)} |")


if __name__ == "__main__":
    main()
