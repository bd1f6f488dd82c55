"""Throughput of refining visual runs against the fixed classifier's, side by side.

    .venv/bin/python benchmarks/refine_throughput.py --task reacher --algo td3 \
        --classifier models/reacher-tcnn.pt --demos demos/reacher-train.h5 --steps 10000

Trains the same task, algorithm and seed for ``--steps`` under ``visual-dense`` with
``refine: off`` and with each mode of ``--mode`` (default vice and query), alternating, and
prints steps/s (of ``model.learn`` alone: set-up, the demonstrations' embedding and the
classifier's loading are excluded; every refinement round, version save and replay-buffer
relabel is inside), the ratio refine-on / refine-off per mode (medians over ``--repeat``
pairs), and the refinement's own seconds (train + relabel) from ``train.json``. Target:
ratio >= 0.8 (issue 15).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np
import torch

from visreward.agents import RunSpec
from visreward.agents.train import train_run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="reacher")
    p.add_argument("--algo", default="td3")
    p.add_argument("--steps", type=int, default=10000)
    p.add_argument("--classifier", required=True)
    p.add_argument("--demos", required=True, help="the classifier's training demonstrations")
    p.add_argument("--mode", action="append", default=None, help="vice, query (repeatable)")
    p.add_argument("--refine-every", type=int, default=2500)
    p.add_argument("--queries", type=int, default=100)
    p.add_argument("--engine", default="sb3")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeat", type=int, default=1)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    modes = args.mode or ["vice", "query"]
    sps: dict[str, list[float]] = {m: [] for m in ["off", *modes]}
    ratios: dict[str, list[float]] = {m: [] for m in modes}
    cost: dict[str, list[dict]] = {m: [] for m in modes}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeat):
            for mode in ["off", *modes]:
                spec = RunSpec(task=args.task, algo=args.algo, reward="visual-dense", seed=0,
                               steps=args.steps, classifier=args.classifier,
                               overrides={"learning_starts": 100} if args.algo != "ppo" else {},
                               eval_every=10 * args.steps, eval_episodes=1,
                               checkpoint_every=10 * args.steps, engine=args.engine,
                               refine=mode, refine_every=args.refine_every,
                               queries=args.queries,
                               demos=None if mode == "off" else args.demos)
                res = train_run(spec, Path(tmp) / f"{mode}-{rep}", torch_threads=args.threads)
                sps[mode].append(float(res["steps_per_s"]))
                if mode != "off":
                    ratios[mode].append(sps[mode][-1] / sps["off"][-1])
                    r = res["refine"]
                    cost[mode].append({k: r[k] for k in ("refine_rounds", "refine_s",
                                                         "relabel_s", "labels_used")})
                print(json.dumps({"rep": rep, "mode": mode, "steps_per_s": sps[mode][-1],
                                  **({"refine": cost[mode][-1]} if mode != "off" else {})}),
                      flush=True)
    print(f"\n{args.task} {args.algo} ({args.engine}), {args.steps} steps, a round every "
          f"{args.refine_every}; medians of {args.repeat}")
    print(f"{'refine':7s} {'steps/s':>8s} {'ratio':>6s}  refinement s (train + relabel)")
    print(f"{'off':7s} {np.median(sps['off']):8.1f}")
    for m in modes:
        c = cost[m][-1]
        print(f"{m:7s} {np.median(sps[m]):8.1f} {np.median(ratios[m]):6.3f}  "
              f"{c['refine_s']:.1f} + {c['relabel_s']:.2f} over {c['refine_rounds']} rounds"
              f"{'' if np.median(ratios[m]) >= 0.8 else '  BELOW TARGET 0.8'}")


if __name__ == "__main__":
    main()
