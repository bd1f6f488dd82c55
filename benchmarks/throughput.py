"""Throughput of visual vs oracle rewards: the same task, algorithm and seed trained for N
steps under ``dense`` and under ``visual-dense``, side by side in one invocation.

    .venv/bin/python benchmarks/throughput.py --task pendulum --algo sac --steps 2000 \
        --classifier runs/clf/pendulum-tcnn.pt

Prints steps/s for each reward and the ratio visual / oracle. ``--repeat N`` trains each pair N
times, alternating, and prints the median steps/s and the median of the N pair ratios (this
VM varies by about 10% from run to run). Without ``--classifier`` a
classifier of ``--arch`` (default ``tcnn``) is trained on 4 fresh expert demos first (its
quality does not matter for speed). Targets on a 2-core CPU: ratio >= 0.90 for SAC, TD3
and DDPG, >= 0.50 for PPO.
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


def _classifier(task: str, arch: str, folder: Path) -> str:
    from visreward.classifiers import train_classifier
    from visreward.demos.collect import collect
    from visreward.tasks import get_task

    ds = collect(get_task(task), 4, seed=0, progress=False)
    clf, _ = train_classifier(ds, arch, seed=0, epochs=1, progress_bar=False)
    path = folder / f"{task}-{arch}.pt"
    clf.save(path)
    return str(path)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", action="append", default=None)
    p.add_argument("--algo", action="append", default=None)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--classifier", default=None, help="checkpoint (one task only)")
    p.add_argument("--classifier-dir", default=None,
                   help="folder of <task>-<arch>.pt checkpoints (e.g. a study's classifiers/)")
    p.add_argument("--arch", default="tcnn")
    p.add_argument("--threads", type=int, default=1, help="torch threads (as visreward train)")
    p.add_argument("--repeat", type=int, default=1,
                   help="train each pair this many times (alternating) and report medians")
    p.add_argument("--subproc", action="store_true",
                   help="PPO's envs step and render in worker processes (vec_env=subproc)")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    tasks = args.task or ["pendulum", "reacher", "pusher", "fetch-reach"]
    algos = args.algo or ["sac", "ppo"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for task in tasks:
            clf = args.classifier
            if clf is None and args.classifier_dir:
                clf = str(Path(args.classifier_dir) / f"{task}-{args.arch}.pt")
            if clf is None:
                clf = _classifier(task, args.arch, folder)
            for algo in algos:
                runs: dict[str, list[float]] = {"dense": [], "visual-dense": []}
                ratios = []
                for rep in range(args.repeat):
                    for reward in ("dense", "visual-dense"):
                        spec = RunSpec(task=task, algo=algo, reward=reward, seed=0,
                                       steps=args.steps,
                                       classifier=clf if reward != "dense" else None,
                                       overrides={"learning_starts": 100} if algo != "ppo"
                                       else ({"vec_env": "subproc"} if args.subproc else {}),
                                       eval_every=10 * args.steps, eval_episodes=1,
                                       checkpoint_every=10 * args.steps)
                        out = folder / f"{task}-{algo}-{reward}-{rep}"
                        # steps/s of model.learn alone (set-up and classifier loading excluded)
                        runs[reward].append(float(train_run(spec, out)["steps_per_s"]))
                    ratios.append(runs["visual-dense"][-1] / runs["dense"][-1])
                sps = {k: float(np.median(v)) for k, v in runs.items()}
                ratio = float(np.median(ratios))
                target = 0.5 if algo == "ppo" else 0.9
                rows.append({"task": task, "algo": algo, "dense_sps": round(sps["dense"], 1),
                             "visual_sps": round(sps["visual-dense"], 1),
                             "ratio": round(ratio, 3), "ratios": [round(r, 3) for r in ratios],
                             "target": target,
                             "meets": ratio >= target})
                print(json.dumps(rows[-1]), flush=True)
    print(f"\n{'task':12s} {'algo':5s} {'dense st/s':>10s} {'visual st/s':>11s} {'ratio':>6s} "
          f"{'target':>6s}")
    for r in rows:
        print(f"{r['task']:12s} {r['algo']:5s} {r['dense_sps']:10.1f} {r['visual_sps']:11.1f} "
              f"{r['ratio']:6.3f} {r['target']:6.2f}{'' if r['meets'] else '  BELOW TARGET'}")


if __name__ == "__main__":
    main()
