"""A plugin with Fetch's two goal-following views from 0.2 m instead of 0.4 m
(``fetch-reach-close``), the probe of docs/results/robot/fetch/README.md ("A closer view"):

    visreward --plugin experiments/fetch_close.py demos collect --task fetch-reach-close ...
"""
import dataclasses

from visreward.tasks import get_task, register_task
from visreward.tasks.camera import CameraSpec

_goal = get_task("fetch-reach-goal")
_views = [dataclasses.replace(v, distance=0.2, name=v.name.replace("goal", "close"))
          for v in _goal.camera.views]
register_task(dataclasses.replace(_goal, name="fetch-reach-close",
                                  camera=CameraSpec.stacked("fetch-close-side+front", *_views)))
