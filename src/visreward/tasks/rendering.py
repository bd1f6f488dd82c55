"""Fast, correct headless rendering of Gymnasium MuJoCo envs.

Three fixes over a plain ``env.render()``:

* shadows and multisampling are switched off before the GL context exists (Pusher's shadow
  map alone costs ~27 ms per 160x160 frame on a 2-core CPU; without it ~2 ms, near-identical);
* the env's GL context is made current before every render: Gymnasium's offscreen viewer
  does not, so with two MuJoCo envs alive in one process the first one renders into the
  second one's context and returns wrong frames;
* segmentation frames (object type and id per pixel) for measuring goal visibility.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")


def make_render_cheap(model: Any) -> None:
    """Turn off light shadows and multisampling, and coarsen the tessellation of spheres and
    capsules, of a ``mujoco.MjModel`` (before the first render creates the GL context)."""
    model.light_castshadow[:] = 0
    model.vis.quality.offsamples = 0
    model.vis.quality.numslices = 16  # default 28: at 160x160 px the facets do not show
    model.vis.quality.numstacks = 10  # default 16


def _skybox_off(viewer: Any) -> None:
    import mujoco

    viewer.scn.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0  # Fetch's skybox: ~0.7 ms a frame


def _offscreen_viewer(env: Any) -> Any:
    renderer = env.unwrapped.mujoco_renderer
    viewer = renderer._get_viewer("rgb_array")  # creates the context on first use
    if not getattr(viewer, "_visreward_ready", False):
        _skybox_off(viewer)
        viewer._visreward_ready = True
    return viewer


def _draw(env: Any, segmentation: bool = False) -> tuple[Any, np.ndarray]:
    """Draw the env's scene in its own context; (viewer, flipped (H, W, 3) uint8 pixels)."""
    import mujoco

    unwrapped = env.unwrapped
    if hasattr(unwrapped, "_render_callback"):
        unwrapped._render_callback()  # Fetch moves its target site here
    v = _offscreen_viewer(env)
    v.make_context_current()
    mujoco.mjv_updateScene(
        v.model, v.data, v.vopt, v.pert, v.cam, mujoco.mjtCatBit.mjCAT_ALL, v.scn
    )
    flags = (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR)
    for f in flags:
        v.scn.flags[f] = int(segmentation)
    try:
        mujoco.mjr_render(v.viewport, v.scn, v.con)
    finally:
        for f in flags:
            v.scn.flags[f] = 0
    rgb = np.empty((v.viewport.height, v.viewport.width, 3), dtype=np.uint8)
    mujoco.mjr_readPixels(rgb, None, v.viewport, v.con)
    return v, np.ascontiguousarray(rgb[::-1])


_IMAGES: dict[str, Any] = {}


@contextmanager
def _cached_image_loads() -> Iterator[None]:
    """Serve repeated ``pygame.image.load(path)`` calls from memory while rendering.

    Gymnasium's Pendulum loads its torque-arrow image from disk on every frame: 0.58 of its
    0.74 ms per frame here. The cached surface is only read (scaled copies are drawn), so the
    frames are identical.
    """
    pygame = sys.modules.get("pygame")
    if pygame is None:
        yield
        return
    load = pygame.image.load

    def cached(file: Any, *args: Any) -> Any:
        if args or not isinstance(file, str):
            return load(file, *args)
        if file not in _IMAGES:
            _IMAGES[file] = load(file)
        return _IMAGES[file]

    pygame.image.load = cached
    try:
        yield
    finally:
        pygame.image.load = load


def render_rgb(env: Any) -> np.ndarray:
    """Render one RGB frame (H, W, 3) uint8 of ``env`` (MuJoCo or not), context-safe.

    For MuJoCo envs this draws the env's own offscreen viewer (its camera, size and scene
    options, so the frame equals ``env.render()``) but reads back only the colour buffer:
    Gymnasium also reads depth, ~0.3 ms a frame.
    """
    if not hasattr(env.unwrapped, "mujoco_renderer"):
        with _cached_image_loads():
            frame = env.unwrapped.render()
        if frame is None:
            raise RuntimeError("env.render() returned None: make the env with "
                               "render_mode='rgb_array'")
        return np.ascontiguousarray(frame, dtype=np.uint8)
    return _draw(env)[1]


def render_segmentation(env: Any) -> np.ndarray:
    """Segmentation frame (H, W, 2) int32 of (object type, object id); -1 is background.

    Gymnasium's own segmentation path overflows uint8 under NumPy 2, so this renders the
    viewer's scene with MuJoCo's segment/id-colour flags and decodes the ids itself.
    """
    v, rgb = _draw(env, segmentation=True)
    img = rgb.astype(np.int64)
    index = img[..., 0] + (img[..., 1] << 8) + (img[..., 2] << 16)  # geom index + 1; 0 = none
    table = np.full((v.scn.ngeom + 1, 2), -1, dtype=np.int32)
    for i in range(v.scn.ngeom):
        g = v.scn.geoms[i]
        table[i + 1] = (g.objtype, g.objid)
    index[(index < 0) | (index > v.scn.ngeom)] = 0
    return table[index]


def marker_pixels(env: Any, markers: Any) -> list[int]:
    """Pixels of each goal marker (``GoalMarker``) in the current segmentation frame."""
    import mujoco

    model = env.unwrapped.model
    seg = render_segmentation(env)
    counts = []
    for m in markers:
        if m.kind == "site":
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, m.name)
            if sid < 0:
                raise ValueError(f"no site named {m.name!r} in the model")
            hit = (seg[..., 0] == int(mujoco.mjtObj.mjOBJ_SITE)) & (seg[..., 1] == sid)
        else:
            if m.kind == "body":
                bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, m.name)
                if bid < 0:
                    raise ValueError(f"no body named {m.name!r} in the model")
                gids = np.flatnonzero((model.geom_bodyid == bid) & (model.geom_rgba[:, 3] > 0))
            else:
                gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, m.name)
                if gid < 0:
                    raise ValueError(f"no geom named {m.name!r} in the model")
                gids = np.array([gid])
            hit = (seg[..., 0] == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(seg[..., 1], gids)
        counts.append(int(hit.sum()))
    return counts
