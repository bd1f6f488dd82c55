"""Can any single camera keep Fetch's target visible? (issue: tasks and cameras, point 3)

Random states as ``tasks_bench.py`` makes them (reset, then 0-99 random actions), on two
disjoint state sets: ``tasks_bench.py``'s own (reset seed 10_000 + i, action seed i, step
counts from ``default_rng(0)``) and a fresh one (50_000 + i, 50_000 + i, ``default_rng(1)``).
Every state is simulated once and copied into one env per camera (qpos, qvel, mocap, goal),
so all cameras see the same states. Prints, per state set, the best cameras' direct
visibility (MuJoCo segmentation: the target is the nearest surface on at least one pixel),
the task camera's, and how many states hide the target from *every* camera: a state hidden
from some cameras but not all is a limit of one view, not of the scene.

    .venv/bin/python experiments/fetch_views.py [--states 400] [--top 5]
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np

from visreward.tasks import get_task
from visreward.tasks.camera import CameraSpec
from visreward.tasks.rendering import marker_pixels

TASK = "fetch-reach"


def cameras() -> list[CameraSpec]:
    look = get_task(TASK).camera
    assert look is not None
    cams = [CameraSpec(distance=1.0, azimuth=float(az), elevation=float(el), lookat=look.lookat,
                       name=f"az{az} el{el}")
            for el in (-10, -25, -45, -65) for az in range(0, 360, 30)]
    cams.append(CameraSpec(distance=1.0, azimuth=90.0, elevation=-89.9, lookat=look.lookat,
                           name="top"))
    return cams


def random_states(n: int, reset0: int, action0: int, rng_seed: int
                  ) -> list[tuple[np.ndarray, ...]]:
    env = get_task(TASK).make_env(render=False)
    rng = np.random.default_rng(rng_seed)
    out = []
    for i in range(n):
        env.reset(seed=reset0 + i)
        env.action_space.seed(action0 + i)
        for _ in range(int(rng.integers(0, 100))):
            env.step(env.action_space.sample())
        d: Any = env.unwrapped.data
        out.append((d.qpos.copy(), d.qvel.copy(), d.mocap_pos.copy(), d.mocap_quat.copy(),
                    np.asarray(env.unwrapped.goal).copy()))  # type: ignore[attr-defined]
    env.close()
    return out


def put_state(env: Any, state: tuple[np.ndarray, ...]) -> None:
    import mujoco

    u = env.unwrapped
    u.data.qpos[:], u.data.qvel[:], u.data.mocap_pos[:], u.data.mocap_quat[:] = state[:4]
    u.goal = state[4].copy()
    mujoco.mj_forward(u.model, u.data)
    u._render_callback()  # moves the target site to the goal


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--states", type=int, default=400)
    p.add_argument("--top", type=int, default=5)
    args = p.parse_args()
    task = get_task(TASK)
    cams = [dataclasses.replace(task.camera, name=f"task camera ({task.camera.name})"),
            *cameras()]
    envs = [dataclasses.replace(task, camera=c).make_env() for c in cams]
    for e in envs:
        e.reset(seed=0)
    for label, seeds in (("tasks_bench.py's states", (10_000, 0, 0)),
                         ("fresh states", (50_000, 50_000, 1))):
        states = random_states(args.states, *seeds)
        vis = np.zeros((len(states), len(cams)), bool)
        for i, st in enumerate(states):
            for k, env in enumerate(envs):
                put_state(env, st)
                vis[i, k] = min(marker_pixels(env, task.goal_markers)) > 0
        pct = 100 * vis.mean(0)
        print(f"\n{label} (reset seeds {seeds[0]}+i, {len(states)} states, {len(cams)} cameras)")
        print(f"  {cams[0].name}: {pct[0]:.1f}% visible")
        for k in np.argsort(-pct[1:])[: args.top] + 1:
            print(f"  {cams[k].name}: {pct[k]:.1f}%")
        print(f"  hidden from every camera: {int((~vis.any(1)).sum())} states; "
              f"hidden from the task camera: {int((~vis[:, 0]).sum())}")
    for e in envs:
        e.close()


if __name__ == "__main__":
    main()
