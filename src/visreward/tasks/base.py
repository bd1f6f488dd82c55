"""The task contract: env factory, oracle measure, success, rewards, camera and expert.

A task defines everything about one problem in one place. The oracle *measure* is the
quantity of the caption of the paper's Table 1: |phi| for Pendulum, the distances D_R, D_P,
D_F for Reacher, Pusher and Fetch. Success per step is ``measure < threshold``.

Oracle rewards (Table 1): dense = -measure; sparse = 0 on success, -1 otherwise. The paper's
table prints the distance cases of the sparse reward with the sign swapped (0 when
D >= 0.01 m); that is a typo, and visreward uses the form the text and the Pendulum column
give: 0 on success.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from visreward.errors import ConfigError
from visreward.tasks.camera import IMAGE_SIZE, CameraSpec

EPISODE_STEPS = 100
"""Every episode lasts this many steps, with no early termination (as in the paper): an env
that terminates holds its terminal state to the end (see :mod:`visreward.tasks.termination`)."""

SUCCESS_WINDOW = 10
"""An episode succeeds when the mean measure over its last this-many steps is below threshold."""

RENDER_FITS = ("resize", "center-crop")
"""The ways a task may declare to fit frames of another size (``Task.render_fit``)."""


class Expert(Protocol):
    """A scripted policy reading privileged simulator state of the *unwrapped* env."""

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None: ...

    def act(self, env: gym.Env, obs: Any) -> np.ndarray: ...


@dataclass(frozen=True)
class GoalMarker:
    """A MuJoCo object that must be visible in frames.

    ``kind`` is 'body' (any visible geom of that body), 'geom' or 'site'.
    """

    kind: str
    name: str

    def __post_init__(self) -> None:
        if self.kind not in ("body", "geom", "site"):
            raise ValueError(
                f"goal marker kind must be 'body', 'geom' or 'site', got {self.kind!r}"
            )


@dataclass(frozen=True)
class Task:
    """One robot task (see the module docstring).

    Attributes:
        name: registry key, e.g. ``"reacher"``.
        env_id: the Gymnasium id, e.g. ``"Reacher-v5"``.
        measure: (unwrapped env) -> float, the oracle measure after the last step.
        threshold: success when ``measure < threshold`` (radians or metres).
        camera: the camera (``None`` for non-MuJoCo envs, which render their own 2D view).
        expert: factory of a scripted expert (its keywords, if it takes any, are the
            expert's options: :meth:`make_expert`), or ``None`` if the user brings their
            own demos.
        goal_markers: MuJoCo objects that must be visible in frames (goal, pushed object).
        env_kwargs: extra keyword arguments for ``gym.make``.
        measure_name: a label for the measure in tables, e.g. ``"D_R [m]"``.
        episode_steps: episode length (100 in the paper).
        setup: optional hook run on the freshly made env (e.g. set a 2D screen size); it
            may return a wrapped env, which ``make_env`` then returns.
        xray: draw the (spherical) goal markers through whatever hides them in RGB frames:
            a half-and-half blend of the marker's colour over its projected disc, no extra
            render pass; see :func:`visreward.tasks.rendering.enable_xray`.
        revision: the version of the task's definition; bump it when a change alters what
            the env does (goals, dynamics), so that stored demos, classifiers and runs made
            under the old definition are redone rather than reused.
        render_fit: how frames of another size than :attr:`image_shape` are brought to it:
            ``"resize"`` (scale the whole frame), ``"center-crop"`` (the largest centred
            square, scaled) or ``None``: a frame of another size is an error naming it.
            See :func:`visreward.tasks.rendering.fit_frame`.
        hyperparams_task: the task whose entries of the hyperparameter YAMLs this one uses
            (a variant of that task, e.g. another view of the same env); ``None``: its own.
    """

    name: str
    env_id: str
    measure: Callable[[gym.Env], float]
    threshold: float
    camera: CameraSpec | None
    expert: Callable[..., Expert] | None = None
    goal_markers: tuple[GoalMarker, ...] = ()
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    measure_name: str = "measure"
    episode_steps: int = EPISODE_STEPS
    setup: Callable[[gym.Env], gym.Env | None] | None = None
    xray: bool = False
    revision: int = 1
    render_fit: str | None = None
    hyperparams_task: str | None = None

    def __post_init__(self) -> None:
        if self.render_fit is not None and self.render_fit not in RENDER_FITS:
            raise ConfigError(
                f"task {self.name!r}: render_fit must be one of {', '.join(RENDER_FITS)} or "
                f"None, got {self.render_fit!r}"
            )
        if not self.threshold > 0:
            raise ConfigError(f"task {self.name!r}: threshold must be > 0, got {self.threshold}")
        if self.xray and self.camera is not None and self.camera.views:
            raise ConfigError(f"task {self.name!r}: x-ray markers are drawn for one view; "
                              f"its camera stacks {len(self.camera.views)}")
        if self.episode_steps < SUCCESS_WINDOW:
            raise ValueError(
                f"task {self.name!r}: episode_steps must be >= {SUCCESS_WINDOW}, "
                f"got {self.episode_steps}"
            )

    def make_expert(self, options: dict[str, Any] | None = None) -> Expert:
        """The scripted expert built with ``options`` (its factory's keywords, e.g.
        Pusher's ``corner``); a task without one, or options it does not take, is refused."""
        if self.expert is None:
            raise ConfigError(f"task {self.name!r} has no scripted expert; bring your own demos")
        if options is not None and not isinstance(options, dict):
            raise ConfigError(f"expert options of {self.name!r} must be a mapping, "
                              f"got {options!r}")
        try:
            return self.expert(**(options or {}))
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"expert options {options!r} of task {self.name!r}: {exc}"
                              ) from None

    # -- environment -------------------------------------------------------------------
    def make_env(self, render: bool = True) -> gym.Env:
        """A fresh env: ``episode_steps`` long (an env that terminates early holds its
        terminal state to the end: :class:`~visreward.tasks.termination.HoldTerminalState`),
        rendering 160x160 RGB frames if ``render`` (fitted as ``render_fit`` says)."""
        from visreward.tasks.rendering import make_render_cheap, set_render_fit
        from visreward.tasks.termination import HoldTerminalState

        kwargs: dict[str, Any] = dict(self.env_kwargs)
        if render:
            kwargs["render_mode"] = "rgb_array"
            if self.camera is not None:
                kwargs.update(
                    width=self.camera.width,
                    height=self.camera.height,
                    default_camera_config=self.camera.mujoco_config(),
                )
        ensure_registered(self.env_id)
        env = gym.make(self.env_id, max_episode_steps=self.episode_steps, **kwargs)
        model = getattr(env.unwrapped, "model", None)
        if model is not None:
            make_render_cheap(model)
        if self.setup is not None:
            env = self.setup(env) or env
        env = HoldTerminalState(env, self.episode_steps)
        if render:
            set_render_fit(env, self.name, self.image_shape[:2], self.render_fit)
        if render and self.camera is not None and (self.camera.views or self.camera.tracks):
            from visreward.tasks.rendering import enable_views

            enable_views(env, self.camera.views or (self.camera,))
        if render and self.xray and self.goal_markers:
            from visreward.tasks.rendering import enable_xray

            enable_xray(env, self.goal_markers)
        return env

    @property
    def image_shape(self) -> tuple[int, int, int]:
        if self.camera is None:
            return (IMAGE_SIZE, IMAGE_SIZE, 3)
        return (self.camera.height, self.camera.width, 3)

    # -- success and oracle rewards ----------------------------------------------------
    def success(self, measure: float) -> bool:
        return bool(measure < self.threshold)

    def dense_reward(self, measure: float) -> float:
        """Oracle dense reward of Table 1: ``-measure``."""
        return -float(measure)

    def sparse_reward(self, measure: float) -> float:
        """Oracle sparse reward of Table 1 (sign typo fixed): 0 on success, -1 otherwise."""
        return 0.0 if self.success(measure) else -1.0

    def with_threshold(self, threshold: float) -> Task:
        return dataclasses.replace(self, threshold=float(threshold))

    def describe(self) -> dict[str, Any]:
        """What is recorded with datasets and checkpoints to identify the task's view."""
        return {
            "name": self.name,
            "env_id": self.env_id,
            "threshold": self.threshold,
            "episode_steps": self.episode_steps,
            "measure_name": self.measure_name,
            "camera": None if self.camera is None else self.camera.to_dict(),
            "xray": self.xray,
            "revision": self.revision,
            "render_fit": self.render_fit,
        }

    @property
    def revision_tag(self) -> str:
        """``""`` for revision 1, else ``":rev<N>"``: appended to stage hashes, so that hashes
        made before revisions existed stay valid for unchanged tasks."""
        return "" if self.revision == 1 else f":rev{self.revision}"


ROBOTICS_NOTICE = ("AdroitHandRelocateDense-v1, AdroitHandHammerDense-v1, "
                   "AdroitHandDoorDense-v1 environment's reward functions were updated")
"""The start of the notice that gymnasium-robotics 1.2.1 to 1.4.2 print on stderr when
imported (through farama-notifications), about Adroit envs that visreward does not use."""


def _import_robotics() -> Any:
    """``gymnasium_robotics``, imported without its Adroit notice. The notice is a
    ``print`` to stderr, not a warning (a warnings filter cannot stop it): stderr is held
    during the import and passed on without that line, so anything else (a real warning)
    still shows."""
    import contextlib
    import io
    import sys

    held = io.StringIO()
    try:
        with contextlib.redirect_stderr(held):
            import gymnasium_robotics
    finally:
        sys.stderr.write("".join(line for line in held.getvalue().splitlines(keepends=True)
                                 if not line.startswith(ROBOTICS_NOTICE)))
    return gymnasium_robotics


def ensure_registered(env_id: str) -> None:
    """Register gymnasium-robotics' envs (Fetch) on demand, after checking MuJoCo's version."""
    if env_id in gym.registry:
        return
    from visreward.compat import check_mujoco

    check_mujoco()
    gym.register_envs(_import_robotics())


def episode_success(measures: np.ndarray, threshold: float, window: int = SUCCESS_WINDOW) -> bool:
    """An episode succeeds when the mean measure over its last ``window`` steps < threshold.

    Args:
        measures: (T,) float, the oracle measure after each step.
    """
    m = np.asarray(measures, dtype=np.float64)
    if m.ndim != 1 or m.size == 0:
        raise ValueError(f"measures must be a non-empty 1-D array, got shape {m.shape}")
    return bool(m[-window:].mean() < threshold)


def episode_length(measures: np.ndarray, threshold: float) -> int:
    """First step (1-based) at which ``measure < threshold`` holds; ``len(measures)`` if never."""
    m = np.asarray(measures, dtype=np.float64)
    hits = np.flatnonzero(m < threshold)
    return int(hits[0]) + 1 if hits.size else int(m.size)


def flat_obs(env: gym.Env, obs: Any) -> np.ndarray:
    """``obs`` of ``env`` as the flat float64 row a dataset records (``states``,
    ``reset_state``): what a replay of a recorded episode is checked against."""
    return np.asarray(gym.spaces.flatten(env.observation_space, obs), dtype=np.float64)
