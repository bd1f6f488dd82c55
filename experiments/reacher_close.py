"""A plugin with a closer goal-following Reacher view, to test whether the classifier's
agreement with the oracle at the 1 cm threshold is a matter of pixels.

``reacher-close`` is ``reacher-goal`` (the top-down camera following the target, the target
drawn through the arm) seen from 0.2 m instead of 0.4 m: about 9.6 px per cm against 4.8
(``reacher-goal``) and 3.1 (``reacher``, the paper's view). It uses Reacher's
hyperparameter entries. Use it with ``visreward --plugin experiments/reacher_close.py ...``
(docs/results/robot/reacher/README.md gives the commands and what they measured).
"""

from __future__ import annotations

import dataclasses

from visreward.tasks import get_task, register_task

_goal = get_task("reacher-goal")
register_task(dataclasses.replace(
    _goal, name="reacher-close",
    camera=dataclasses.replace(_goal.camera, distance=0.2, name="reacher-close")))
