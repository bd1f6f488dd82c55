"""Issue 33: from which step of a demonstration can a trained policy finish the task?

Each successful demonstration is replayed to step k (k = 0: its own reset, where the expert
has not yet acted; :func:`visreward.agents.demo_starts.replay`), then a trained run's
deterministic policy acts for the episode's remaining steps. Printed per k: the share of
episodes that succeed (the task's rule) and the median final measure. Where the policy
succeeds from k = 1 but not from k = 0, what it lacks is the expert's first action.

    .venv/bin/python experiments/start_handover.py RUN --demos D.h5 [--steps 0 1 2 5 10 20]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from visreward.agents.demo_starts import replay, start_paths
from visreward.agents.spec import load_run
from visreward.demos.dataset import load_dataset
from visreward.tasks import episode_success, get_task


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("run", type=Path)
    p.add_argument("--demos", required=True)
    p.add_argument("--steps", type=int, nargs="+", default=[0, 1, 2, 5, 10, 20])
    p.add_argument("--episodes", type=int, default=20, help="demonstrations used")
    a = p.parse_args(argv)
    spec, model = load_run(a.run)
    task = get_task(spec.task)
    paths = start_paths(load_dataset(a.demos).episodes)[: a.episodes]
    env = task.make_env(render=False)
    print(f"{a.run}: {len(paths)} demonstrations\n")
    print("| start step | success | final measure (median) |")
    print("|---|---|---|")
    for k in a.steps:
        wins, finals = [], []
        for path in paths:
            obs, _ = replay(env, path, k) if k else env.reset(seed=path.seed)
            measures = [task.measure(env)] * k
            for _ in range(task.episode_steps - k):
                obs, *_ = env.step(model.predict(obs, deterministic=True)[0])
                measures.append(task.measure(env))
            wins.append(episode_success(np.asarray(measures), task.threshold))
            finals.append(measures[-1])
        print(f"| {k} | {np.mean(wins):.2f} | {np.median(finals):.3f} |")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
