"""Guards against package versions known to break visreward."""

from __future__ import annotations

from visreward.errors import SetupError

MUJOCO_KNOWN_GOOD = "3.11.0"


def check_mujoco() -> None:
    """Refuse a MuJoCo that breaks FetchReach-v4.

    Every MuJoCo from 3.12 on (4.0.1 included) fails inside ``gym.make("FetchReach-v4")``
    with an AssertionError in gymnasium-robotics' ``set_joint_qpos``; 3.11.0 works with
    gymnasium 1.4.0, gymnasium-robotics 1.4.2 and stable-baselines3 2.9.2.
    """
    import mujoco

    parts = tuple(int(p) for p in mujoco.__version__.split(".")[:2] if p.isdigit())
    if parts >= (3, 12):
        raise SetupError(
            f"mujoco {mujoco.__version__} is installed, but every mujoco from 3.12 on breaks "
            f"gymnasium-robotics' FetchReach-v4 (AssertionError in set_joint_qpos). "
            f"Install the tested version: pip install mujoco=={MUJOCO_KNOWN_GOOD}"
        )
