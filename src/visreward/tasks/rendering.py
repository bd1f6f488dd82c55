"""Fast, correct headless rendering of Gymnasium MuJoCo envs.

Three fixes over a plain ``env.render()``:

* shadows and multisampling are switched off before the GL context exists (Pusher's shadow
  map alone costs ~27 ms per 160x160 frame on a 2-core CPU; without it ~2 ms, near-identical);
* the env's GL context is made current before every render: Gymnasium's offscreen viewer
  does not, so with two MuJoCo envs alive in one process the first one renders into the
  second one's context and returns wrong frames;
* segmentation frames (object type and id per pixel) for measuring goal visibility.

Optionally (:func:`enable_xray`, a task's ``xray`` flag) spherical goal markers are drawn
*through* whatever hides them: each marker's disc, projected with the scene's camera, is
blended half and half with the frame, so a target behind the arm shows as a red tint on it.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from visreward.errors import ConfigError

os.environ.setdefault("MUJOCO_GL", "egl")
# Mesa's software rasteriser (llvmpipe, what EGL and OSMesa run on a machine without a GPU)
# splits every frame over one thread per core; a 160x160 frame is too small to gain from it
# and two rendering processes then fight over the cores: recording 60 Fetch episodes took
# 30.8 s on one thread against 32.0 s on two, and 19.5 s against 26.9 s in two processes
# (the same frames). A GPU driver ignores it; a user's own setting is kept.
os.environ.setdefault("LP_NUM_THREADS", "1")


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


VIEWS_ATTR = "_visreward_views"
"""Attribute of the unwrapped env holding its stacked views (set by :func:`enable_views`)."""


def enable_views(env: Any, views: Any) -> None:
    """Draw every frame of ``env`` as ``views`` (``CameraSpec`` s) stacked from top to
    bottom: each view is rendered into its own strip of the frame's viewport, with its own
    aspect ratio, and the frame is read back once. A view with a ``track`` site or body looks
    at its current position in every frame (one view alone may track, too)."""
    import mujoco

    model = env.unwrapped.model
    total = sum(int(view.height) for view in views)
    targets, top = [], 0
    for view in views:
        cam = mujoco.MjvCamera()
        for key, value in view.mujoco_config().items():  # the pose gymnasium's camera gets
            setattr(cam, key, value)
        follow: tuple[str, int] | None = None
        if view.track is not None:
            for kind, obj in (("site", mujoco.mjtObj.mjOBJ_SITE),
                              ("body", mujoco.mjtObj.mjOBJ_BODY)):
                oid = mujoco.mj_name2id(model, obj, view.track)
                if oid >= 0:
                    follow = (kind, int(oid))
                    break
            else:
                raise ConfigError(
                    f"camera {view.name!r} tracks {view.track!r}, which is neither a site nor "
                    f"a body of the model (sites: {_names(model, 'site')}; bodies: "
                    f"{_names(model, 'body')})")
        # GL's rows count from the bottom; the frame is flipped after it is read back
        rect = mujoco.MjrRect(0, total - top - int(view.height), int(view.width),
                              int(view.height))
        targets.append((cam, rect, follow))
        top += int(view.height)
    setattr(env.unwrapped, VIEWS_ATTR, tuple(targets))


def _names(model: Any, kind: str) -> str:
    import mujoco

    obj, count = {"site": (mujoco.mjtObj.mjOBJ_SITE, model.nsite),
                  "body": (mujoco.mjtObj.mjOBJ_BODY, model.nbody)}[kind]
    names = [mujoco.mj_id2name(model, obj, i) for i in range(count)]
    return ", ".join(n for n in names if n) or "none"


def _draw(env: Any, segmentation: bool = False) -> tuple[Any, np.ndarray]:
    """Draw the env's scene in its own context; (viewer, flipped (H, W, 3) uint8 pixels)."""
    import mujoco

    unwrapped = env.unwrapped
    if hasattr(unwrapped, "_render_callback"):
        unwrapped._render_callback()  # Fetch moves its target site here
    v = _offscreen_viewer(env)
    v.make_context_current()
    views = getattr(unwrapped, VIEWS_ATTR, None)
    flags = (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR)
    try:
        for f in flags:
            v.scn.flags[f] = int(segmentation)
        for cam, rect, follow in views or ((v.cam, v.viewport, None),):
            if follow is not None:  # where the site or body is now (after _render_callback)
                kind, oid = follow
                cam.lookat[:] = (v.data.site_xpos if kind == "site" else v.data.xpos)[oid]
            mujoco.mjv_updateScene(
                v.model, v.data, v.vopt, v.pert, cam, mujoco.mjtCatBit.mjCAT_ALL, v.scn
            )
            mujoco.mjr_render(rect, v.scn, v.con)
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


XRAY_ATTR = "_visreward_xray"
"""Attribute of the unwrapped env holding its x-ray markers (set by :func:`enable_xray`)."""


def marker_objects(model: Any, markers: Any) -> list[tuple[int, np.ndarray]]:
    """``(mjtObj type, ids)`` of each goal marker (``GoalMarker``) of ``model``."""
    import mujoco

    out = []
    for m in markers:
        if m.kind == "site":
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, m.name)
            if sid < 0:
                raise ValueError(f"no site named {m.name!r} in the model")
            out.append((int(mujoco.mjtObj.mjOBJ_SITE), np.array([sid])))
        elif m.kind == "body":
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, m.name)
            if bid < 0:
                raise ValueError(f"no body named {m.name!r} in the model")
            gids = np.flatnonzero((model.geom_bodyid == bid) & (model.geom_rgba[:, 3] > 0))
            out.append((int(mujoco.mjtObj.mjOBJ_GEOM), gids))
        else:
            gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, m.name)
            if gid < 0:
                raise ValueError(f"no geom named {m.name!r} in the model")
            out.append((int(mujoco.mjtObj.mjOBJ_GEOM), np.array([gid])))
    return out


def enable_xray(env: Any, markers: Any, alpha: float = 0.5) -> None:
    """Draw ``markers`` (spheres) through occluders in every :func:`render_rgb` frame of
    ``env``: the pixels of a marker's projected disc become ``(1 - alpha) * frame + alpha *
    marker colour``, whether the marker is seen or hidden there."""
    import mujoco

    if not 0.0 < alpha <= 1.0:
        raise ValueError(f"x-ray alpha must be in (0, 1], got {alpha}")
    model = env.unwrapped.model
    objs = {(t, int(i)) for t, ids in marker_objects(model, markers) for i in ids}
    sphere = int(mujoco.mjtGeom.mjGEOM_SPHERE)
    for t, i in objs:
        kind = (model.site_type if t == int(mujoco.mjtObj.mjOBJ_SITE) else model.geom_type)[i]
        if int(kind) != sphere:
            raise ValueError(f"x-ray markers must be spheres; marker object {i} has MuJoCo "
                             f"geom type {int(kind)}")
    setattr(env.unwrapped, XRAY_ATTR, (frozenset(objs), float(alpha)))


_Disc = tuple[slice, slice, np.ndarray, np.ndarray]  # rows, cols, inside mask, RGB colour


def _xray_discs(env: Any, v: Any) -> list[_Disc] | None:
    """The x-ray markers of the scene ``v`` last drew, projected into the frame as discs
    (row slice, column slice, mask inside that box, colour 0-255); ``None`` when ``env``
    has no x-ray markers. Markers are spheres, projected with the scene's GL camera as
    ``mjr_render`` sets up its frustum, so no second render pass is needed."""
    import mujoco

    cfg = getattr(env.unwrapped, XRAY_ATTR, None)
    if cfg is None:
        return None
    objs, _alpha = cfg
    scn = v.scn
    h, w = v.viewport.height, v.viewport.width
    cam = mujoco.mjv_averageCamera(scn.camera[0], scn.camera[1])  # the two eyes: mono view
    pos, fwd, up = (np.asarray(a, dtype=np.float64) for a in (cam.pos, cam.forward, cam.up))
    right = np.cross(fwd, up)
    near, bottom, top = cam.frustum_near, cam.frustum_bottom, cam.frustum_top
    half_w = 0.5 * w / h * (top - bottom)  # mjr_render matches the viewport's aspect
    discs: list[_Disc] = []
    for i in range(scn.ngeom):
        g = scn.geoms[i]
        if (int(g.objtype), int(g.objid)) not in objs:
            continue
        d = np.asarray(g.pos, dtype=np.float64) - pos
        z = float(d @ fwd)
        if z <= near:
            continue
        px_per_m = near / z * w / (2 * half_w)
        u = (float(d @ right) * near / z - (cam.frustum_center - half_w)) / (2 * half_w) * w
        row = h - (float(d @ up) * near / z - bottom) / (top - bottom) * h
        r = float(g.size[0]) * px_per_m
        r0, r1 = max(int(row - r) - 1, 0), min(int(row + r) + 2, h)
        c0, c1 = max(int(u - r) - 1, 0), min(int(u + r) + 2, w)
        if r0 >= r1 or c0 >= c1:
            continue  # off-frame
        rr, cc = np.ogrid[r0:r1, c0:c1]
        inside = (cc + 0.5 - u) ** 2 + (rr + 0.5 - row) ** 2 <= r * r  # pixel centres
        colour = 255.0 * np.asarray(g.rgba[:3], dtype=np.float64)
        discs.append((slice(r0, r1), slice(c0, c1), inside, colour))
    return discs


def xray_pixels(env: Any) -> int:
    """Pixels the x-ray markers cover in the next frame, seen or hidden (0 without x-ray)."""
    v, rgb = _draw(env)
    mask = np.zeros(rgb.shape[:2], dtype=bool)
    for rows, cols, inside, _ in _xray_discs(env, v) or []:
        mask[rows, cols] |= inside
    return int(mask.sum())


FIT_ATTR = "_visreward_fit"
"""Attribute of the unwrapped env holding ``(task name, (H, W), render_fit)``, set by
``Task.make_env``: :func:`render_rgb` checks (and fits) every frame to that size."""

def set_render_fit(env: Any, task: str, size: tuple[int, int], fit: str | None) -> None:
    """Make :func:`render_rgb` give ``size`` (H, W) frames of ``env``: as rendered, else
    fitted by ``fit``, else a :class:`~visreward.errors.ConfigError` naming the size."""
    setattr(env.unwrapped, FIT_ATTR, (task, (int(size[0]), int(size[1])), fit))


def fit_frame(
    frame: np.ndarray, size: tuple[int, int], fit: str | None, task: str = ""
) -> np.ndarray:
    """``frame`` (h, w, 3) uint8 at ``size`` (H, W).

    ``fit``: ``"resize"`` scales the whole frame (bilinear; the aspect ratio changes unless
    h/w = H/W); ``"center-crop"`` cuts the largest centred region of the target's aspect
    ratio, then scales it (the aspect ratio is kept, the sides are lost); ``None`` accepts
    only frames already at ``size``.
    """
    h, w = frame.shape[:2]
    if (h, w) == size:
        return frame
    if fit is None:
        raise ConfigError(
            f"task {task!r} renders {h}x{w} frames (height x width), not the {size[0]}x"
            f"{size[1]} that classifiers take; declare how to fit them: "
            f"Task(..., render_fit='resize') or render_fit='center-crop'"
        )
    if fit == "center-crop":
        ch, cw = min(h, w * size[0] // size[1]), min(w, h * size[1] // size[0])
        top, left = (h - ch) // 2, (w - cw) // 2
        frame = frame[top:top + ch, left:left + cw]
        if frame.shape[:2] == size:
            return np.ascontiguousarray(frame)
    from PIL import Image

    img = Image.fromarray(np.ascontiguousarray(frame))
    return np.asarray(img.resize((size[1], size[0]), Image.Resampling.BILINEAR))


def render_rgb(env: Any) -> np.ndarray:
    """Render one RGB frame (H, W, 3) uint8 of ``env`` (MuJoCo or not), context-safe.

    For MuJoCo envs this draws the env's own offscreen viewer (its camera, size and scene
    options, so the frame equals ``env.render()``) but reads back only the colour buffer:
    Gymnasium also reads depth, ~0.3 ms a frame. An env made by ``Task.make_env`` gives
    frames of the task's size, fitted as its ``render_fit`` says (see :func:`fit_frame`).
    """
    fit = getattr(env.unwrapped, FIT_ATTR, None)
    if not hasattr(env.unwrapped, "mujoco_renderer"):
        with _cached_image_loads():
            frame = env.unwrapped.render()
        if frame is None:
            raise RuntimeError("env.render() returned None: make the env with "
                               "render_mode='rgb_array'")
        rgb = np.ascontiguousarray(frame, dtype=np.uint8)
    else:
        v, rgb = _draw(env)
        discs = _xray_discs(env, v)
        if discs:
            alpha = getattr(env.unwrapped, XRAY_ATTR)[1]
            for rows, cols, inside, colour in discs:
                box = rgb[rows, cols]
                box[inside] = np.rint((1.0 - alpha) * box[inside] + alpha * colour)
    if fit is not None:
        task, size, how = fit
        rgb = fit_frame(rgb, size, how, task)
    return rgb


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
    """Pixels of each goal marker (``GoalMarker``) in the current segmentation frame: where
    the marker itself is the nearest surface (x-ray tints do not count)."""
    seg = render_segmentation(env)
    return [int(((seg[..., 0] == t) & np.isin(seg[..., 1], ids)).sum())
            for t, ids in marker_objects(env.unwrapped.model, markers)]
