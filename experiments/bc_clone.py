"""Behaviour cloning alone on a dataset's demonstration transitions: how much of a task do
the demonstrations teach without any reward?

    .venv/bin/python experiments/bc_clone.py --demos D.h5 --task reacher \
        --kinds expert,noisy-expert [--iters 5000] [--episodes 20]

Fits an MLP policy ([256, 256], tanh output in the action box scaled to [-1, 1]) by mean
squared error on the (observation, action) pairs of the chosen episode kinds
(:func:`visreward.agents.demo_buffer.demo_transitions`), then runs it deterministically on
seeded episodes (seeds 1000, 1001, ...) and prints its success rate and median final
measure. Used by docs/results/demos-in-learner.md to choose Reacher's demonstration mix.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th

from visreward.agents.demo_buffer import demo_transitions
from visreward.demos.dataset import load_dataset
from visreward.tasks import get_task
from visreward.tasks.base import episode_success


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--demos", required=True)
    ap.add_argument("--task", required=True)
    ap.add_argument("--kinds", default="expert,slow-expert")
    ap.add_argument("--iters", type=int, default=5000)
    ap.add_argument("--episodes", type=int, default=20)
    args = ap.parse_args()
    th.set_num_threads(1)
    th.manual_seed(0)
    tr = demo_transitions(load_dataset(args.demos), args.kinds.split(","))
    task = get_task(args.task)
    env = task.make_env(render=False)
    lo, hi = env.action_space.low, env.action_space.high
    x = th.tensor(tr.obs)
    y = th.tensor(2 * (tr.actions - lo) / (hi - lo) - 1).clamp(-1, 1)
    net = th.nn.Sequential(th.nn.Linear(x.shape[1], 256), th.nn.ReLU(), th.nn.Linear(256, 256),
                           th.nn.ReLU(), th.nn.Linear(256, y.shape[1]), th.nn.Tanh())
    opt = th.optim.Adam(net.parameters(), 1e-3)
    for _ in range(args.iters):
        i = th.randint(0, len(x), (256,))
        loss = ((net(x[i]) - y[i]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    succ, final = [], []
    for ep in range(args.episodes):
        obs, _ = env.reset(seed=1000 + ep)
        measures = []
        for _ in range(task.episode_steps):
            a = net(th.tensor(obs, dtype=th.float32)).detach().numpy()
            obs, *_ = env.step(lo + (a + 1) * (hi - lo) / 2)
            measures.append(task.measure(env))
        succ.append(episode_success(np.array(measures), task.threshold))
        final.append(measures[-1])
    print(f"transitions {len(x)} ({args.kinds}), final BC loss {loss.item():.4f}")
    print(f"BC success {np.mean(succ):.2f} on {args.episodes} episodes, median final "
          f"measure {np.median(final):.4f}")


if __name__ == "__main__":
    main()
