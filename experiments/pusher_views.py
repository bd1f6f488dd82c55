"""Which camera shows Pusher's object and goal best? (issue 33, Deliver 2)

The success boundary is the object's centre within 1 cm of the goal's: on the goal disc
(radius 8 cm) the object (radius 5 cm) leaves a red ring 3 cm wide, and 1 cm off centre
makes one side of the ring 1 cm narrower. So a view must show the object and the goal
(the arm, which pushes from behind and above, must not hide them) and resolve a
centimetre at the goal. For each camera, on the same states (every camera sees each state,
copied into its own env):

* the expert's states: ``--episodes`` expert episodes (test seeds), every 5th step, and the
  last step of each (where a success frame is decided);
* random states: reset, then 0-99 random actions, as ``benchmarks/tasks_bench.py``'s.

it prints the share of states with the object and the goal each directly visible (MuJoCo
segmentation: the marker is the nearest surface on at least one pixel), how much of the
object the arm hides (its visible pixels over its pixels with the arm moved away), how
often the object is inside the frame, how much of the goal disc the arm hides (the same
ratio: on a success frame the object itself covers most of the disc, so this is the ring's
share), and the resolution at the goal: pixels per centimetre, from the goal disc's area at
a reset (the object away from it). Command:

    .venv/bin/python experiments/pusher_views.py [--episodes 20] [--states 200]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import Any

import numpy as np

from visreward.demos.collect import episode_policy
from visreward.tasks import get_task
from visreward.tasks.camera import CameraSpec
from visreward.tasks.rendering import marker_pixels

TASK = "pusher"
CENTRE = (0.45, -0.2, -0.3)
"""Between the object's start region (x 0.25-0.65, y -0.35 to -0.05) and the goal
(0.45, -0.05): a camera looking here frames both."""
GOAL_RADIUS_CM = 8.0


def cameras() -> list[CameraSpec]:
    cams = []
    for dist in (0.45, 0.55, 0.7):
        for el in (-90.0, -75.0, -60.0):
            for az in ((180.0,) if el == -90.0 else (0.0, 90.0, 180.0, 270.0)):
                cams.append(CameraSpec(dist, az, el, CENTRE, f"d{dist} az{az:.0f} el{el:.0f}"))
    return cams


def states(task: Any, episodes: int, n_random: int) -> dict[str, list[tuple[np.ndarray, ...]]]:
    """The expert's states (every 5th step, and each episode's last), random states."""
    env = task.make_env(render=False)
    u: Any = env.unwrapped
    out: dict[str, list[tuple[np.ndarray, ...]]] = {"expert": [], "expert, last step": [],
                                                     "random": []}
    for s in range(episodes):
        seed = 1_000_000 + s
        obs, _ = env.reset(seed=seed)  # as record_episode steps an expert episode
        env.action_space.seed(seed)
        act = episode_policy(task, env, seed)
        for t in range(task.episode_steps):
            obs, *_ = env.step(np.asarray(act(env, obs), dtype=np.float32))
            if t % 5 == 4:
                out["expert"].append((u.data.qpos.copy(), u.data.qvel.copy()))
        out["expert, last step"].append((u.data.qpos.copy(), u.data.qvel.copy()))
    rng = np.random.default_rng(0)
    for i in range(n_random):
        env.reset(seed=10_000 + i)
        env.action_space.seed(i)
        for _ in range(int(rng.integers(0, 100))):
            env.step(env.action_space.sample())
        out["random"].append((u.data.qpos.copy(), u.data.qvel.copy()))
    env.close()
    return out


def put_state(env: Any, state: tuple[np.ndarray, ...], arm_away: bool = False) -> None:
    """``state`` into ``env``; ``arm_away``: the arm's 7 joints at 0 (its pose at rest, off
    the object's region), so that nothing but the frame's edge can hide the object."""
    import mujoco

    u = env.unwrapped
    u.data.qpos[:], u.data.qvel[:] = state
    if arm_away:
        u.data.qpos[:7] = 0.0
    mujoco.mj_forward(u.model, u.data)


def measure(env: Any, task: Any, st: list[tuple[np.ndarray, ...]]) -> dict[str, float]:
    """On ``st``: % with the object / the goal visible; the object's visible pixels over its
    pixels with the arm away (median and 5th percentile over states with it in the frame);
    % of states with the object in the frame (arm away: at least 80% of its median size)."""
    goal_m, obj_m = task.goal_markers
    seen, ref = [], []
    for s in st:
        put_state(env, s)
        seen.append(marker_pixels(env, (goal_m, obj_m)))
        put_state(env, s, arm_away=True)
        ref.append(marker_pixels(env, (goal_m, obj_m)))
    px, ref_a = np.array(seen, float), np.array(ref, float)
    inside = ref_a[:, 1] >= 0.8 * np.median(ref_a[:, 1])
    share = px[inside, 1] / ref_a[inside, 1]
    goal_share = px[:, 0] / np.maximum(ref_a[:, 0], 1)
    return {"obj": 100 * (px[:, 1] > 0).mean(), "goal": 100 * (px[:, 0] > 0).mean(),
            "share": float(np.median(share)), "share5": float(np.percentile(share, 5)),
            "inside": 100 * inside.mean(), "goal_share": float(np.median(goal_share))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--states", type=int, default=200)
    args = p.parse_args()
    task = get_task(TASK)
    assert task.camera is not None
    cams = [dataclasses.replace(task.camera, name=f"task camera ({task.camera.name})"),
            *cameras()]
    envs = [dataclasses.replace(task, camera=c).make_env() for c in cams]
    sets = states(task, args.episodes, args.states)
    print(f"{len(sets['expert'])} expert states (every 5th step of {args.episodes} test-seed "
          f"episodes), their {len(sets['expert, last step'])} last steps, "
          f"{len(sets['random'])} random states")
    print("per set: object visible % / goal visible % / object's visible share, median "
          "(5th percentile) / object in frame % / goal's visible share, median")
    print(f"{'camera':<30} {'px/cm':>5}  " + "  ".join(f"{n:<32}" for n in sets))
    for cam, env in zip(cams, envs, strict=True):
        env.reset(seed=0)  # the object away from the goal: the disc's unoccluded area
        px_cm = math.sqrt(marker_pixels(env, task.goal_markers[:1])[0] / math.pi) / GOAL_RADIUS_CM
        cells = []
        for st in sets.values():
            m = measure(env, task, st)
            cells.append(f"{m['obj']:3.0f} / {m['goal']:3.0f} / {m['share']:.2f} "
                         f"({m['share5']:.2f}) / {m['inside']:3.0f} / {m['goal_share']:.2f}")
        print(f"{cam.name:<30} {px_cm:5.2f}  " + "  ".join(f"{c:<32}" for c in cells))
    for e in envs:
        e.close()


if __name__ == "__main__":
    main()
