"""A/B of task views: each view's classifier scored on the *same states*.

    .venv/bin/python experiments/view_ab.py \
        --arm fetch-reach=runs/clf/fetch-reach-tcnn.pt \
        --arm fetch-reach-2v=runs/clf/fetch-reach-2v-tcnn.pt \
        --policy runs/fetch-sac-vice/checkpoints/step-000010000/model.zip --algo sac --engine sbx

Tasks that differ only in their camera step alike, so the same seeds and the same policy
give the same trajectories in every arm; only the pictures differ. For each arm (a task and
its classifier) this prints, on two sets of states:

* slow, noisy expert approaches (``reward_grading.approach_frames``): mean P per band of
  the oracle measure, in multiples of the success threshold, and Spearman's rank
  correlation of P with -measure on the failure frames (how well P grades the approach);
* a policy's rollouts (``--policy``, deterministic actions): the share of its failure
  frames that the classifier calls successes, the mean P there, and the median measure of
  those false successes (a policy trained on a visual reward goes to these).

A view helps when it lowers the policy frames' false successes without losing the grading.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

sys.path.insert(0, str(Path(__file__).parent))
from reward_grading import approach_frames, rollout_frames

from visreward.classifiers import SuccessClassifier
from visreward.tasks import get_task

BANDS = (0, 1, 2, 4, 8, 16, np.inf)


def _scores(clf: SuccessClassifier, frames: np.ndarray) -> np.ndarray:
    return np.asarray(clf.predict(frames), dtype=np.float64)


def grading_row(p: np.ndarray, measure: np.ndarray, threshold: float) -> list[str]:
    """Mean P per band, then Spearman's rho of P with -measure on the failure frames."""
    ratio = measure / threshold
    cells = []
    for lo, hi in itertools.pairwise(BANDS):
        m = (ratio >= lo) & (ratio < hi)
        cells.append(f"{p[m].mean():.3f}" if m.any() else "-")
    fail = ratio >= 1
    rho = spearmanr(p[fail], -measure[fail]).statistic if fail.sum() > 2 else float("nan")
    return [*cells, f"{rho:.3f}"]


def policy_row(p: np.ndarray, measure: np.ndarray, threshold: float,
               clf_threshold: float) -> list[str]:
    fail = measure >= threshold
    false = fail & (p >= clf_threshold)
    med = f"{np.median(measure[false]):.3f}" if false.any() else "-"
    return [f"{fail.sum()}", f"{false.sum() / max(fail.sum(), 1):.3f}", f"{p[fail].mean():.3f}",
            med, f"{(p[~fail] >= clf_threshold).mean():.3f}" if (~fail).any() else "-"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--arm", action="append", required=True, metavar="TASK=CLASSIFIER",
                    help="a task and the classifier trained on its frames (repeat)")
    ap.add_argument("--policy", default=None, help="an agent's model.zip to roll out")
    ap.add_argument("--algo", default="sac")
    ap.add_argument("--engine", default="sbx")
    ap.add_argument("--episodes", type=int, default=10, help="approaches and rollouts each")
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--plugin", action="append", default=[], help="module registering tasks")
    args = ap.parse_args()
    from visreward.plugins import load_plugins

    load_plugins(args.plugin)
    arms = []
    for a in args.arm:
        name, sep, path = a.partition("=")
        if not sep:
            raise SystemExit(f"--arm takes TASK=CLASSIFIER, got {a!r}")
        task = get_task(name)
        clf = SuccessClassifier.load(path)
        clf.check_compatible(task.name, task.camera.to_dict() if task.camera else None,
                             task.revision)
        arms.append((task, clf, Path(path).name))
    threshold = arms[0][0].threshold

    head = "| arm | " + " | ".join(f"P at {lo}-{hi}" for lo, hi in
                                      itertools.pairwise(BANDS))
    print(f"Slow noisy expert approaches, {args.episodes} episodes (seed {args.seed}); "
          f"bands in multiples of the threshold {threshold}\n")
    print(head.replace("inf", "") + " | Spearman rho (failures) |")
    print("|---" * (len(BANDS) + 1) + "|")
    for task, clf, label in arms:
        frames, measure = approach_frames(task.name, args.episodes, args.seed)
        row = grading_row(_scores(clf, frames), measure, threshold)
        print(f"| {task.name} ({label}) | " + " | ".join(row) + " |")
    if args.policy is None:
        return
    from visreward.agents.spec import load_model

    model = load_model(args.algo, Path(args.policy), engine=args.engine)

    def policy_of(_seed: int) -> Any:
        def act(e: gym.Env, o: Any) -> np.ndarray:
            return model.predict(gym.spaces.flatten(e.observation_space, o),
                                 deterministic=True)[0]
        return act

    seeds = range(args.seed + 100, args.seed + 100 + args.episodes)
    print(f"\nRollouts of {args.policy} (deterministic), {args.episodes} episodes\n")
    print("| arm | failure frames | called success | mean P on failures | median measure "
          "of false successes | success frames called success |")
    print("|---|---|---|---|---|---|")
    for task, clf, label in arms:
        frames, measure = rollout_frames(task, seeds, policy_of)
        row = policy_row(_scores(clf, frames), measure, threshold, clf.threshold)
        print(f"| {task.name} ({label}) | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
