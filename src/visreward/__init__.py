"""visreward: teach robots tasks from pictures instead of hand-written reward code."""

from __future__ import annotations

import os

# Headless MuJoCo rendering; must be set before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
# Mesa's software rasterizer (llvmpipe) draws 160x160 frames 20-40% faster on the calling
# thread than with its worker threads, which would also compete with RL training.
os.environ.setdefault("LP_NUM_THREADS", "0")
# Pendulum draws with pygame (SDL): no window, no audio device.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

__version__ = "0.1.0"
