"""visreward: teach robots tasks from pictures instead of hand-written reward code."""

from __future__ import annotations

import os

# Headless MuJoCo rendering; must be set before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
