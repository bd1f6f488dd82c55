"""Foundation benchmark: per task, step ms, render ms, goal visibility, expert success and
the time to collect the paper's 20 demonstrations (10 train + 10 test).

    .venv/bin/python benchmarks/tasks_bench.py [--task NAME] [--episodes 100] [--states 200]

Visibility uses MuJoCo's segmentation rendering: a state counts as visible when every goal
marker of the task (the target; for Pusher also the object) covers at least one pixel.
It is measured on ``--states`` random states (a reset, then a random number of random
steps) and on every 10th frame of the expert episodes. "shown %" also counts a goal that is
hidden but drawn through its occluder by the task's x-ray (``Task.xray``: Fetch), i.e. on
screen; for other tasks it equals "visible %".
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from visreward.demos.collect import TEST_SEED, TRAIN_SEED, collect, record_episode
from visreward.tasks import TASKS, Task, get_task
from visreward.tasks.rendering import marker_pixels, render_rgb, xray_pixels


def _step_render_ms(task: Task, n: int = 300) -> tuple[float, float]:
    env = task.make_env()
    env.reset(seed=0)
    env.action_space.seed(0)
    render_rgb(env)  # create the context
    step_t = render_t = 0.0
    for i in range(n):
        a = env.action_space.sample()
        t0 = time.perf_counter()
        env.step(a)
        t1 = time.perf_counter()
        render_rgb(env)
        render_t += time.perf_counter() - t1
        step_t += t1 - t0
        if i % 100 == 99:
            env.reset()
    env.close()
    return 1000 * step_t / n, 1000 * render_t / n


def _random_visibility(task: Task, states: int) -> tuple[float, float, float]:
    """(% of states with every marker directly visible, % with the goal shown in the frame,
    directly or drawn through the arm by the task's x-ray, median marker pixels)."""
    env = task.make_env()
    rng = np.random.default_rng(0)
    visible, shown, pixels = [], [], []
    for i in range(states):
        env.reset(seed=10_000 + i)
        env.action_space.seed(i)
        for _ in range(int(rng.integers(0, 100))):
            env.step(env.action_space.sample())
        px = marker_pixels(env, task.goal_markers)
        visible.append(min(px) > 0)
        shown.append(visible[-1] or (task.xray and xray_pixels(env) > 0))
        pixels.append(min(px))
    env.close()
    return (100.0 * float(np.mean(visible)), 100.0 * float(np.mean(shown)),
            float(np.median(pixels)))


def _expert(task: Task, episodes: int) -> tuple[float, float, float]:
    env = task.make_env()
    ok, lengths, visible = [], [], []
    for s in range(episodes):
        ep = record_episode(task, env, seed=TEST_SEED + 500_000 + s)
        ok.append(ep.episode_success)
        lengths.append(ep.episode_length)
        if task.goal_markers and s < 20:
            # re-run the episode's states for visibility at every 10th step
            env.reset(seed=ep.seed)
            for t, a in enumerate(ep.actions):
                env.step(a)
                if t % 10 == 9:
                    visible.append(min(marker_pixels(env, task.goal_markers)) > 0)
    env.close()
    vis = 100.0 * float(np.mean(visible)) if visible else float("nan")
    return 100.0 * float(np.mean(ok)), float(np.mean(lengths)), vis


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", action="append", default=None)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--states", type=int, default=200)
    args = p.parse_args()
    names = args.task or TASKS.names()
    header = (f"{'task':12s} {'step ms':>8s} {'render ms':>9s} {'visible %':>9s} {'shown %':>7s} "
              f"{'(px med)':>8s} {'vis expert %':>12s} {'expert succ %':>13s} "
              f"{'mean len':>8s} {'20 demos s':>10s}")
    rows = []
    for name in names:
        task = get_task(name)
        step_ms, render_ms = _step_render_ms(task)
        if task.goal_markers:
            vis, shown, px = _random_visibility(task, args.states)
        else:  # 2-D render: the whole scene is always shown
            vis = shown = px = float("nan")
        succ, length, vis_exp = _expert(task, args.episodes)
        t0 = time.perf_counter()
        collect(task, 10, TRAIN_SEED, progress=False)
        collect(task, 10, TEST_SEED, progress=False)
        demo_s = time.perf_counter() - t0
        rows.append(f"{name:12s} {step_ms:8.2f} {render_ms:9.2f} {vis:9.1f} {shown:7.1f} {px:8.0f} "
                    f"{vis_exp:12.1f} {succ:13.1f} {length:8.1f} {demo_s:10.1f}")
        print(rows[-1], flush=True)
    print()
    print(header)
    print("\n".join(rows))


if __name__ == "__main__":
    main()
