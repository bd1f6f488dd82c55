"""Issue 33: does Pusher's critic rate the demonstrations' actions above the actor's?

Probe 7 (docs/results/pusher.md) Q-filtered the BC term on Pusher and the learner lost the
push by 2000 steps. A hypothesis there: -D_P is flat until the object moves, so the critic
has nothing to rate a push above another action by, and the filter clones nothing. This
script measures it. It trains probe 7's recipe (SAC on SBX, the oracle's dense reward x10,
half of every batch from the expert demonstrations, a LayerNorm critic, the BC term of
weight 5 with the Q-filter, the actor cloned first) and, at every curve point, scores a
fixed sample of the demonstration rows with the critic (the minimum of its Qs):
Q(s, a_demo) against Q(s, pi(s)) (the actor's deterministic action), the share where the
demonstration's is higher (what the Q-filter keeps), and the actions' distance.

    .venv/bin/python experiments/pusher_critic.py --demos D.h5 --steps 4000 --every 500 \
        --clone-steps 100000 --out runs/pusher-critic

``--critic-steps N`` fits the critic to the demonstrations for N updates after the cloning
(``critic_pretrain_steps``); ``--reward sparse`` or ``constant`` trains on the oracle's
sparse reward or the control's -1 (the dense reward alone is scaled by 10, as in probe 7),
``--reward visual-dense --classifier C.pt`` on a classifier's (the demonstrations then of
the classifier's task, e.g. ``--task pusher-close``); ``--control bc-only`` evaluates the
recipe's cloned actor as it is (no RL step: ``--steps`` and the critic's view unused).
``--checkpoint-every N`` writes a checkpoint every N steps (default: at the end only), and
``--resume`` continues a stopped run from its newest one (``visreward train --resume``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import jax
import numpy as np

ROWS = 1024


def critic_gap(model: Any, obs: np.ndarray, act: np.ndarray) -> dict[str, float]:
    """The critic's minimum Q of the demonstration actions and of the actor's own on the
    same states; the share where the demonstration's is higher; mean |a_demo - a_pi|."""
    pol = model.policy
    qf, actor = pol.qf_state, pol.actor_state
    key = jax.random.PRNGKey(0)
    pi = np.asarray(actor.apply_fn(actor.params, obs).mode())

    def q(a: np.ndarray) -> np.ndarray:
        out = qf.apply_fn(qf.params, obs, a, rngs={"dropout": key})
        return np.asarray(out).min(axis=0)[:, 0]

    q_demo, q_pi = q(act), q(pi)
    return {"q_demo": float(q_demo.mean()), "q_pi": float(q_pi.mean()),
            "demo_above": float((q_demo > q_pi).mean()),
            "action_gap": float(np.linalg.norm(act - pi, axis=1).mean())}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--demos", required=True, help="expert demonstrations (.h5) of pusher")
    p.add_argument("--task", default="pusher")
    p.add_argument("--steps", type=int, default=4000)
    p.add_argument("--every", type=int, default=500)
    p.add_argument("--clone-steps", type=int, default=100000)
    p.add_argument("--no-qfilter", action="store_true", help="the BC term unfiltered")
    p.add_argument("--critic-steps", type=int, default=0,
                   help="critic_pretrain_steps: the critic fitted to the demonstrations first")
    p.add_argument("--reward", default="dense", help="the oracle's dense or sparse reward, "
                   "or constant (the control)")
    p.add_argument("--classifier", default=None, help="the classifier of a visual reward")
    p.add_argument("--control", default="", choices=("", "bc-only", "no-demo-batch"),
                   help="a control arm of the recipe (RunSpec.control)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a SAC hyperparameter over the recipe's (e.g. ent_coef=auto_0.01)")
    p.add_argument("--checkpoint-every", type=int, default=0,
                   help="a checkpoint every N steps (default: at the end only)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in --out from its newest checkpoint")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    from visreward.agents import RunSpec, callbacks
    from visreward.agents.algos import parse_overrides
    from visreward.agents.train import train_run
    from visreward.io import read_json, write_json_atomic

    overrides = {"policy_kwargs": {"net_arch": [256, 256], "layer_norm": True},
                 "bc_weight": 5, "bc_qfilter": not a.no_qfilter,
                 "bc_pretrain_steps": a.clone_steps, "learning_starts": 0,
                 "reward_scale": 10 if a.reward == "dense" else 1}
    if a.control:  # a control arm has no BC term (RunSpec.control)
        del overrides["bc_weight"], overrides["bc_qfilter"]
    if a.critic_steps:
        overrides["critic_pretrain_steps"] = a.critic_steps
    overrides.update(parse_overrides(a.set))
    spec = RunSpec(task=a.task, algo="sac", reward=a.reward, seed=a.seed, steps=a.steps,
                   classifier=a.classifier, control=a.control, overrides=overrides,
                   eval_every=a.every, eval_episodes=10,
                   checkpoint_every=a.checkpoint_every or max(a.steps, 1), engine="sbx",
                   demo_ratio=0.5, demo_kinds=["expert"], demos=a.demos)
    gap_file = Path(a.out) / "critic_gap.json"
    rows: list[dict[str, Any]] = read_json(gap_file) if a.resume and gap_file.exists() else []
    record = callbacks.LearningCurve.record

    def scored(self: Any) -> dict[str, Any]:  # each curve point, with the critic's view
        row = record(self)
        rb = self.model.replay_buffer
        idx = np.random.default_rng(0).integers(0, rb.demo_size, ROWS)
        gap = critic_gap(self.model, rb.demo_obs[idx], rb.demo_actions[idx])
        rows[:] = [r for r in rows if r["step"] < row["step"]]  # a resumed run's repeats
        rows.append({"step": row["step"], "success_rate": row["success_rate"],
                     "final_measure": row["mean_final_measure"], **gap})
        print(json.dumps(rows[-1]), flush=True)
        write_json_atomic(gap_file, rows)  # each point, whole, for --resume
        return row

    callbacks.LearningCurve.record = scored  # type: ignore[method-assign]
    try:
        train_run(spec, Path(a.out), resume=a.resume)
    finally:
        callbacks.LearningCurve.record = record  # type: ignore[method-assign]
    print("| step | success | final D_P [m] | Q(s, a_demo) | Q(s, pi(s)) | demo above | "
          "|a_demo - pi| |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['step']} | {r['success_rate']:.2f} | {r['final_measure']:.3f} | "
              f"{r['q_demo']:.2f} | {r['q_pi']:.2f} | {r['demo_above']:.2f} | "
              f"{r['action_gap']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
