"""A/B of the refinement's regularisers, offline, on one classifier and one policy's frames.

    .venv/bin/python experiments/refine_regularisers.py --task fetch-reach \
        --classifier C.pt --train-demos D.h5 --test-demos T.h5 \
        --policy RUN/checkpoints/step-000010000/model.zip --algo sac --engine sbx

The policy's rollout frames (``--episodes``, sampled actions, oracle distances kept) are the
VICE negatives; each variant of :class:`~visreward.refine.RefineSettings` then runs
``--rounds`` rounds of ``fit_tail`` from the same classifier, as a ``vice`` run does. For
each it prints what the refined classifier does on:

* the test demos' success frames: mean P (a refinement must keep them successes);
* the policy's frames: mean P, and the share of its failure frames with P >= 0.5;
* slow, noisy expert approaches (experiments/reward_grading.py): Spearman's rho of P with
  -distance on their failure frames, and the *approach gain* of each success-head reward:
  its mean within 2 thresholds of the goal minus its mean at 8 to 16 thresholds. A reward
  with no gain teaches no approach, however right its 0/1 decisions are.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

sys.path.insert(0, str(Path(__file__).parent))
from reward_grading import approach_frames, rollout_frames

from visreward.agents.spec import load_model
from visreward.classifiers import SuccessClassifier
from visreward.demos.dataset import load_dataset
from visreward.refine.classifier import OnlineClassifier
from visreward.refine.modes import RefineSettings
from visreward.rewards import get_reward
from visreward.tasks import get_task

VARIANTS = {
    "smooth 0.1 + mixup 1 (the old default)": {"label_smoothing": 0.1, "mixup": 1.0},
    "mixup 1 only": {"mixup": 1.0},
    "smooth 0.1 only": {"label_smoothing": 0.1},
    "neither (the default)": {},
}


def policy_frames(task_name: str, model_path: str, algo: str, engine: str, episodes: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Frames and oracle measures of ``episodes`` rollouts of a run's policy (sampled
    actions, as it explores)."""
    model = load_model(algo, Path(model_path), engine=engine)

    def act(e: gym.Env, o: Any) -> np.ndarray:
        return model.predict(gym.spaces.flatten(e.observation_space, o), deterministic=False)[0]

    return rollout_frames(get_task(task_name), range(777, 777 + episodes), lambda _s: act)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", required=True)
    p.add_argument("--classifier", required=True)
    p.add_argument("--train-demos", required=True)
    p.add_argument("--test-demos", required=True)
    p.add_argument("--policy", required=True, help="a run's model.zip")
    p.add_argument("--algo", default="sac")
    p.add_argument("--engine", default="sbx")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--rounds", type=int, default=4)
    args = p.parse_args()
    task = get_task(args.task)
    thr = task.threshold
    base = SuccessClassifier.load(args.classifier, engine="torch")
    emb_clf = OnlineClassifier(base)
    train = load_dataset(args.train_demos).frame_set()
    test = load_dataset(args.test_demos).frame_set()
    pol_x, pol_d = policy_frames(args.task, args.policy, args.algo, args.engine, args.episodes)
    app_x, app_d = approach_frames(args.task, 20, 5000)
    e_train = emb_clf.embed(train.frames)
    pos, neg = e_train[train.success], e_train[~train.success]
    e_test_pos = emb_clf.embed(test.frames[test.success])
    e_pol, e_app = emb_clf.embed(pol_x), emb_clf.embed(app_x)
    near, far = app_d < 2 * thr, (app_d >= 8 * thr) & (app_d < 16 * thr)
    fail_app, fail_pol = app_d >= thr, pol_d >= thr
    rewards = ("visual-dense", "visual-logit")
    print(f"{args.task}: classifier {args.classifier}; policy {args.policy}: {len(pol_d)} "
          f"frames, median distance {np.median(pol_d):.3f}; {args.rounds} rounds of "
          f"{RefineSettings().updates} updates, policy frames as negatives")
    print("| variant | P test successes | P policy frames | policy false-success share | "
          "rho(P, -d) approaches | " + " | ".join(f"{r} approach gain" for r in rewards) + " |")
    print("|" + "---|" * (5 + len(rewards)))
    rows = [("as trained (no refinement)", None)] + [(k, v) for k, v in VARIANTS.items()]
    for name, kw in rows:
        clf = OnlineClassifier(base, RefineSettings(**kw) if kw is not None else None)
        if kw is not None:
            rng = np.random.default_rng(0)
            for _ in range(args.rounds):
                clf.fit_tail(pos, neg, rng, neg_extra=e_pol)
        pt, pp, pa = (clf.heads_from_embedding(e) for e in (e_test_pos, e_pol, e_app))
        gains = []
        for r in rewards:
            v = get_reward(r).reward(pa, clf.threshold)
            gains.append(f"{v[near].mean() - v[far].mean():.3f}")
        rho = spearmanr(pa[fail_app], -app_d[fail_app])[0]
        print(f"| {name} | {pt.mean():.3f} | {pp.mean():.3f} | "
              f"{np.mean(pp[fail_pol] >= 0.5):.3f} | {rho:.3f} | " + " | ".join(gains) + " |")


if __name__ == "__main__":
    main()
