"""The four tasks of the paper: Pendulum, Reacher, Pusher and Fetch Reach.

Cameras were chosen by measuring goal visibility with MuJoCo's segmentation rendering
(``benchmarks/tasks_bench.py``): the defaults hide the target in a few percent of states
(Reacher ~3 %, Fetch ~7 %) and Pusher's object often sits behind the arm, which the paper
names as the cause of its worst visual-reward results.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np

from visreward.tasks.base import GoalMarker, Task
from visreward.tasks.camera import IMAGE_SIZE, CameraSpec


def _pendulum_measure(env: gym.Env) -> float:
    theta = float(env.unwrapped.state[0])  # type: ignore[attr-defined]
    return abs((theta + np.pi) % (2 * np.pi) - np.pi)


def _pendulum_setup(env: gym.Env) -> None:
    # Pendulum draws with pygame; setting the screen size before the first render gives
    # native 160x160 frames with no resize.
    env.unwrapped.screen_dim = IMAGE_SIZE  # type: ignore[attr-defined]


def _body_xy(env: gym.Env, name: str) -> np.ndarray:
    u: Any = env.unwrapped
    return np.asarray(u.data.body(name).xpos[:2], dtype=np.float64)


def _reacher_measure(env: gym.Env) -> float:
    return float(np.linalg.norm(_body_xy(env, "fingertip") - _body_xy(env, "target")))


def _pusher_measure(env: gym.Env) -> float:
    # Planar distance: the object's centre sits ~5 cm above the goal disc, so a 3-D distance
    # could never fall below the paper's 0.01 m.
    return float(np.linalg.norm(_body_xy(env, "object") - _body_xy(env, "goal")))


def _fetch_measure(env: gym.Env) -> float:
    u: Any = env.unwrapped
    grip = u._utils.get_site_xpos(u.model, u.data, "robot0:grip")
    return float(np.linalg.norm(np.asarray(grip) - np.asarray(u.goal)))


# Fetch meshes that this task's camera never shows (measured with segmentation frames):
# 19k of the scene's 34k triangles. Moving them to a geom group that is not drawn changes
# no pixel of the frame and no physics (groups only filter what is drawn), and saves about
# a third of the software-rendering time.
_FETCH_OFFSCREEN_BODIES = (
    "robot0:estop_link", "robot0:laser_link", "robot0:head_pan_link", "robot0:head_tilt_link",
    "robot0:torso_lift_link", "robot0:torso_fixed_link",
)
HIDDEN_GEOM_GROUP = 5


FETCH_GOAL_MIN_Z = 0.42
"""Lowest goal height (m) of the ``fetch-reach`` task. gymnasium-robotics samples goals in a
0.15 m cube around the gripper's start, down to z = 0.385, but the gripper's grip point goes
no lower than about z = 0.417 (its fingers meet the table). Under the paper's 1 cm threshold
every goal below about 0.407 is out of reach for any policy: 14 of 200 seeds (7 %), the whole
of the scripted expert's failures, and the cause of all-negative demonstrations that look
like success. Goals below this height are drawn again (see :class:`ReachableGoal`)."""


class ReachableGoal(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Fetch: after each reset, draw the goal again (from the env's own seeded ``np_random``,
    with its own ``_sample_goal``) until it is at least ``min_z`` high, and return the
    observation of that goal. Deterministic for a given reset seed."""

    def __init__(self, env: gym.Env, min_z: float = FETCH_GOAL_MIN_Z, max_draws: int = 1000):
        gym.utils.RecordConstructorArgs.__init__(self, min_z=min_z, max_draws=max_draws)
        gym.Wrapper.__init__(self, env)
        self.min_z, self.max_draws = float(min_z), int(max_draws)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        u: Any = self.env.unwrapped
        if u.goal[2] >= self.min_z:
            return obs, info
        for _ in range(self.max_draws):
            u.goal = u._sample_goal().copy()
            if u.goal[2] >= self.min_z:
                return u._get_obs(), info
        raise RuntimeError(f"no goal at z >= {self.min_z} in {self.max_draws} draws")


class JointIndexedUtils:
    """gymnasium-robotics' ``mujoco_utils`` for one Fetch env, with ``robot_get_obs``
    reading the robot's joints at addresses looked up once, not by name twice per joint on
    every step (15 joints: about 0.3 ms, a fifth of a Fetch step). The same arrays: every
    robot joint of Fetch is a hinge or a slide (one qpos and one qvel entry), and the
    original's array of one-entry copies, squeezed, is those entries copied in order. Any
    other call, or other joint names, goes to the original."""

    def __init__(self, utils: Any, model: Any, joint_names: Any) -> None:
        import mujoco

        self._utils, self._joint_names = utils, joint_names
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
               for n in joint_names if n.startswith("robot")]
        one_entry = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
        self.indexed = bool(ids) and all(i >= 0 and model.jnt_type[i] in one_entry
                                         for i in ids)
        self._qpos = np.asarray([model.jnt_qposadr[i] for i in ids], dtype=np.intp)
        self._qvel = np.asarray([model.jnt_dofadr[i] for i in ids], dtype=np.intp)

    def __getattr__(self, name: str) -> Any:
        if name == "_utils":  # not set yet (copy, unpickling): no delegation to recurse on
            raise AttributeError(name)
        return getattr(self._utils, name)

    def robot_get_obs(self, model: Any, data: Any, joint_names: Any) -> tuple[Any, Any]:
        if not self.indexed or joint_names is not self._joint_names or data.qpos is None:
            return self._utils.robot_get_obs(model, data, joint_names)
        return np.squeeze(data.qpos[self._qpos]), np.squeeze(data.qvel[self._qvel])


def _fetch_setup(env: gym.Env) -> gym.Env:
    import mujoco

    fetch: Any = env.unwrapped
    model = fetch.model
    for name in _FETCH_OFFSCREEN_BODIES:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid >= 0:
            model.geom_group[model.geom_bodyid == bid] = HIDDEN_GEOM_GROUP
    fetch._utils = JointIndexedUtils(fetch._utils, model, fetch._model_names.joint_names)
    return ReachableGoal(env)


def _expert(name: str) -> Any:
    def factory(**options: Any) -> Any:
        from visreward.tasks.experts import EXPERTS

        return EXPERTS[name](**options)

    return factory


REACHER_CAMERA = CameraSpec(
    distance=0.62, azimuth=90.0, elevation=-90.0, lookat=(0.0, 0.0, 0.0), name="reacher-top"
)
PUSHER_CAMERA = CameraSpec(
    distance=1.1, azimuth=180.0, elevation=-80.0, lookat=(0.3, -0.1, -0.3), name="pusher-steep"
)
# Pusher from half the distance, from the side the arm does not reach over (beyond the
# paper): 3.7 px per cm at the goal against PUSHER_CAMERA's 1.75, where 1 cm is the success
# boundary; on the expert's last steps the arm hides none of the object and 13% of the
# goal's ring around it, against 39% through PUSHER_CAMERA (experiments/pusher_views.py,
# docs/results/pusher.md "A view for the classifier").
PUSHER_CLOSE_CAMERA = CameraSpec(
    distance=0.55, azimuth=270.0, elevation=-60.0, lookat=(0.45, -0.2, -0.3),
    name="pusher-close",
)
FETCH_CAMERA = CameraSpec(
    distance=1.0, azimuth=90.0, elevation=-25.0, lookat=(1.3, 0.75, 0.55), name="fetch-side"
)
# Two views of the goal region, side (x, z) over front (y, z), each a 160x80 strip: a single
# view cannot tell the gripper *on* the goal from the gripper in front of or behind it, and
# a policy rewarded through the side view parks it 14 to 19 cm off in depth (README).
FETCH_TWO_VIEWS = CameraSpec.stacked(
    "fetch-side+front",
    CameraSpec(0.5, 90.0, -15.0, (1.3, 0.75, 0.58), "fetch-side-strip", height=IMAGE_SIZE // 2),
    CameraSpec(0.5, 0.0, -15.0, (1.3, 0.75, 0.58), "fetch-front-strip", height=IMAGE_SIZE // 2),
)

# The same two directions, but each view follows the goal marker (site target0) at 0.4 m,
# so the goal sits at the centre of both strips in every frame: a success looks alike for
# every goal, and the camera can be closer in than a fixed view that must frame the whole
# goal region (2.4 px per cm in each strip, against 1.9 for FETCH_TWO_VIEWS). The front view
# looks back at the robot (azimuth 180), so the arm is behind the gripper, not in front of
# the goal. Beyond the paper (README, Tasks).
FETCH_GOAL_VIEWS = CameraSpec.stacked(
    "fetch-goal-side+front",
    CameraSpec(0.4, 90.0, -15.0, (1.3, 0.75, 0.58), "fetch-goal-side", height=IMAGE_SIZE // 2,
               track="target0"),
    CameraSpec(0.4, 180.0, -15.0, (1.3, 0.75, 0.58), "fetch-goal-front",
               height=IMAGE_SIZE // 2, track="target0"),
)

# The same two views from 0.2 m (twice the pixels per cm): through FETCH_GOAL_VIEWS the
# classifier of robot-fetch agreed with the oracle on only 91-94% of a policy's visited
# states, which hover at the 1 cm threshold; through these, trained with noisy-expert
# episodes whose success frames fill the 1 cm ball, a seed-0 probe agreed on 98.5%
# (docs/results/robot/fetch-close/README.md).
FETCH_CLOSE_VIEWS = CameraSpec.stacked(
    "fetch-close-side+front",
    *(dataclasses.replace(v, distance=0.2, name=v.name.replace("goal", "close"))
      for v in FETCH_GOAL_VIEWS.views),
)

# Reacher from above, following the target at 0.4 m (4.8 px per cm, against 3.1 for
# REACHER_CAMERA), with the target drawn through what covers it (Task.xray): a fingertip on
# the target shows a red-tinted fingertip at the centre, a link over it a red disc on the
# link, where the paper's view shows "target covered" for both (README, Tasks).
REACHER_GOAL_CAMERA = CameraSpec(
    distance=0.4, azimuth=90.0, elevation=-90.0, lookat=(0.0, 0.0, 0.0), name="reacher-goal",
    track="target",
)

# The same, from 0.2 m (about 9.6 px per cm): at Reacher's 1 cm threshold the classifier
# through REACHER_CAMERA (3.1 px per cm) calls 12-15% of a policy's visited states wrongly
# where the fingertip hovers near the threshold; through this view it agreed with the
# oracle on 98% (docs/results/robot/reacher-close/README.md).
REACHER_CLOSE_CAMERA = dataclasses.replace(REACHER_GOAL_CAMERA, distance=0.2,
                                           name="reacher-close")

BUILTIN_TASKS: tuple[Task, ...] = (
    Task(
        name="pendulum",
        env_id="Pendulum-v1",
        measure=_pendulum_measure,
        threshold=0.15,
        camera=None,
        expert=_expert("pendulum"),
        measure_name="|phi| [rad]",
        setup=_pendulum_setup,
    ),
    Task(
        name="reacher",
        env_id="Reacher-v5",
        measure=_reacher_measure,
        threshold=0.01,
        camera=REACHER_CAMERA,
        expert=_expert("reacher"),
        goal_markers=(GoalMarker("geom", "target"),),
        measure_name="D_R [m]",
    ),
    Task(
        name="pusher",
        env_id="Pusher-v5",
        measure=_pusher_measure,
        threshold=0.01,
        camera=PUSHER_CAMERA,
        expert=_expert("pusher"),
        goal_markers=(GoalMarker("body", "goal"), GoalMarker("body", "object")),
        measure_name="D_P [m]",
        # revision 2: the corner-push expert (its demonstrations differ from the bar pusher's)
        revision=2,
    ),
    Task(
        name="fetch-reach",
        env_id="FetchReach-v4",
        measure=_fetch_measure,
        threshold=0.01,
        camera=FETCH_CAMERA,
        expert=_expert("fetch-reach"),
        goal_markers=(GoalMarker("site", "target0"),),
        measure_name="D_F [m]",
        setup=_fetch_setup,
        # revisions: 2 goals below FETCH_GOAL_MIN_Z are drawn again; 3 x-ray target (xray=True);
        # 4 x-ray off again (frames as in 2): in a 2-seed A/B the T-CNN's test accuracy fell
        # by 0.07 with it (see the README); Task.xray keeps it available
        revision=4,
    ),
)
_FETCH = BUILTIN_TASKS[-1]
_REACHER = next(t for t in BUILTIN_TASKS if t.name == "reacher")
_PUSHER = next(t for t in BUILTIN_TASKS if t.name == "pusher")
BUILTIN_TASKS += (
    # Fetch Reach through FETCH_TWO_VIEWS (beyond the paper; its env, goals and expert are
    # fetch-reach's): a visual reward is far harder to exploit through it (README, Tasks)
    dataclasses.replace(_FETCH, name="fetch-reach-2v", camera=FETCH_TWO_VIEWS,
                        hyperparams_task="fetch-reach"),
    # Reacher through REACHER_GOAL_CAMERA, the target drawn through the arm (beyond the paper)
    dataclasses.replace(_REACHER, name="reacher-goal", camera=REACHER_GOAL_CAMERA,
                        xray=True, hyperparams_task="reacher"),
    # ...and from half the distance, twice the pixels per cm (beyond the paper)
    dataclasses.replace(_REACHER, name="reacher-close", camera=REACHER_CLOSE_CAMERA,
                        xray=True, hyperparams_task="reacher"),
    # the same through FETCH_GOAL_VIEWS: two views that follow the goal (beyond the paper)
    dataclasses.replace(_FETCH, name="fetch-reach-goal", camera=FETCH_GOAL_VIEWS,
                        hyperparams_task="fetch-reach"),
    # ...and from half the distance (beyond the paper)
    dataclasses.replace(_FETCH, name="fetch-reach-close", camera=FETCH_CLOSE_VIEWS,
                        hyperparams_task="fetch-reach"),
    # Pusher through PUSHER_CLOSE_CAMERA: pusher's env, goal, expert, reward and threshold
    # (beyond the paper)
    dataclasses.replace(_PUSHER, name="pusher-close", camera=PUSHER_CLOSE_CAMERA,
                        hyperparams_task="pusher"),
)
