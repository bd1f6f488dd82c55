"""Throughput of a run that learns from demonstrations against the same run without: the
same task, algorithm, engine, seed and hyperparameters, trained with ``demo_ratio`` 0 and R
in turn, in one invocation.

    .venv/bin/python benchmarks/demo_throughput.py --task fetch-reach --engine sbx \
        --steps 3000 --repeat 3

Prints steps/s (``model.learn`` alone: set-up, demonstration loading and JAX's first
compilation before the first update are in it, as in every run) for each arm and the
median of the pair ratios with / without; the target is 0.9 or better at the same
update-to-data ratio. By default both arms use the task's own entry (the packaged
demonstration entry, with its BC term and LayerNorm, is not applied: ``--recipe`` applies
it to the demonstration arm too, which measures the recipe's cost as well). Demonstrations:
``--demos PATH``, else 10 expert + 10 slow-expert episodes recorded first.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from visreward.agents import RunSpec
from visreward.agents.algos import hyperparams
from visreward.agents.train import train_run


def _demos(task: str, folder: Path) -> str:
    from visreward.demos.collect import collect
    from visreward.demos.dataset import save_dataset
    from visreward.tasks import get_task

    ds = collect(get_task(task), 10, seed=0, slow_episodes=10, progress=False)
    return str(save_dataset(ds, folder / f"{task}-demos.h5"))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="fetch-reach")
    p.add_argument("--algo", default="sac")
    p.add_argument("--engine", default="sbx")
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--ratio", type=float, default=0.5)
    p.add_argument("--demos", default=None)
    p.add_argument("--repeat", type=int, default=3, help="pairs, alternating; medians")
    p.add_argument("--recipe", action="store_true",
                   help="the demonstration arm uses the packaged demonstration entry")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        demos = args.demos or _demos(args.task, folder)
        plain = hyperparams(args.algo, args.task)
        sps: dict[float, list[float]] = {0.0: [], args.ratio: []}
        for rep in range(args.repeat):
            for ratio in (0.0, args.ratio):
                own = {} if ratio and args.recipe else {"policy_kwargs": plain.get(
                    "policy_kwargs", {}), "bc_weight": 0}
                spec = RunSpec(task=args.task, algo=args.algo, reward="dense", seed=0,
                               steps=args.steps, engine=args.engine, demo_ratio=ratio,
                               demos=demos if ratio else None,
                               overrides={"learning_starts": 100, **own},
                               eval_every=10 * args.steps, eval_episodes=1,
                               checkpoint_every=10 * args.steps)
                res = train_run(spec, folder / f"run-{ratio}-{rep}")
                sps[ratio].append(float(res["steps_per_s"]))
            print(json.dumps({"rep": rep, "without": sps[0.0][-1],
                              "with": sps[args.ratio][-1]}), flush=True)
        ratios = [w / o for w, o in zip(sps[args.ratio], sps[0.0], strict=True)]
        print(f"\n{args.task} {args.algo} on {args.engine}, {args.steps} steps, "
              f"{args.repeat} pairs: without {np.median(sps[0.0]):.1f} steps/s, with "
              f"demo_ratio {args.ratio:g}{' (recipe)' if args.recipe else ''} "
              f"{np.median(sps[args.ratio]):.1f} steps/s, ratio {np.median(ratios):.3f} "
              f"(pairs {', '.join(f'{r:.3f}' for r in ratios)}; target >= 0.90)")


if __name__ == "__main__":
    main()
