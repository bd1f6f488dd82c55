"""The run contract and the environments a run trains and evaluates on."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecEnvWrapper

from visreward.agents.algos import ALGORITHMS
from visreward.agents.demo_buffer import check_demo_kinds, check_demo_ratio
from visreward.agents.demo_starts import DemoStarts, StartPath
from visreward.agents.engines import DEFAULT_ENGINE, get_engine
from visreward.agents.interventions import Intervene, Intervener
from visreward.devices import torch_device
from visreward.errors import ConfigError, VisrewardError
from visreward.io import (
    read_json,
    write_json_atomic,  # noqa: F401  (re-exported for old imports)
)
from visreward.refine.modes import RefineSettings, check_refine_mode
from visreward.rewards import TaskEnv, VecVisualReward, get_reward
from visreward.rewards.base import FrameClassifier
from visreward.tasks import get_task

CURVE_SEED = 5_000_000
"""Base seed of the short oracle evaluations of the learning curve."""
TEST_EPISODE_SEED = 3_000_000
"""Base seed of ``visreward evaluate``'s test episodes (disjoint from training seeds)."""
CONTROLS = ("bc-only", "no-demo-batch")
"""The control arms of a demonstration run (``demo_ratio`` > 0), beside the ``constant``
reward (:data:`visreward.rewards.CONTROL_REWARDS`):

* ``bc-only``: the recipe's cloned actor (``bc_pretrain_steps``), evaluated as it is, with
  no RL step (``steps`` 0, reward ``constant``: nothing reads a reward);
* ``no-demo-batch``: the recipe with every lever of its demonstration entries (the critic,
  the cloned actor and the critic's fit to the demonstrations before RL, ``learning_starts``,
  the demonstration starts) but no demonstration rows in the batch and no BC term, so that
  against the run without the control only the demonstrations in the learner's batch
  differ."""


def run_slug(task: str, algo: str, reward: str, seed: int, *, tag: str = "",
             refine: str = "off", demo_ratio: float = 0.0, control: str = "",
             demo_episodes: int | None = None) -> str:
    """A run's name and folder in a study:
    ``task/algo/reward[@tag][+refine][+demosR[xN]][+control]/seedN``, where ``xN`` is the
    number of demonstration episodes when limited; a ``bc-only`` run, which reads no reward,
    is ``task/algo/bc-only+demosR[xN]/seedN`` (:attr:`RunSpec.slug`)."""
    name = f"{reward}@{tag}" if tag else reward
    if control == "bc-only":
        name = "bc-only"
    if refine != "off":
        name = f"{name}+{refine}"
    if demo_ratio:
        name = f"{name}+demos{demo_ratio:g}" + (f"x{demo_episodes}" if demo_episodes else "")
    if control and control != "bc-only":
        name = f"{name}+{control}"
    return f"{task}/{algo}/{name}/seed{seed}"


@dataclass(frozen=True)
class RunSpec:
    """One training run: task x algorithm x reward x seed at a step budget.

    Attributes:
        task, algo, reward: registry names.
        seed: the run's seed (model, envs).
        steps: environment steps to train for (> 0).
        classifier: path of a classifier checkpoint (required for visual rewards).
        overrides: hyperparameter overrides (``key: value``).
        eval_every: steps between learning-curve points.
        eval_episodes: oracle test episodes per learning-curve point.
        checkpoint_every: steps between checkpoints (model + replay buffer).
        threshold: success-threshold override of the task (``None``: the task's).
        tag: a label appended to the reward in the run's slug (a study sets it to the
            reward classifier's architecture: ``visual-dense@tcnn``).
        engine: the library that trains it, ``sb3`` or ``sbx`` (see agents.engines).
        refine: how the classifier keeps learning during RL: ``off`` (the paper's fixed
            classifier), ``vice`` or ``query`` (visual rewards only; see visreward.refine).
        refine_every: environment steps between refinement rounds.
        queries: the most labels a ``query`` run asks for.
        demos: the demonstrations a refining run takes its positives from (``None``: the
            training data recorded in the classifier checkpoint).
        refine_options: a refining run's :class:`~visreward.refine.RefineSettings` that
            differ from the defaults (``{"updates": 200, "window": 5000}``).
        demo_ratio: the share of every gradient step's batch drawn from demonstration
            transitions (off-policy algorithms; 0, the paper's setting, draws none; see
            :mod:`visreward.agents.demo_buffer`). Their source is ``demos``, else the
            classifier's recorded training data.
        demo_kinds: the episode kinds whose transitions count (``None``: expert and
            slow-expert, :data:`~visreward.agents.demo_buffer.DEFAULT_DEMO_KINDS`).
        demo_episodes: learn from the first N episodes of those kinds only (``None``: all).
        control: ``""``, or a control arm of the demonstration recipe (:data:`CONTROLS`).
    """

    task: str
    algo: str
    reward: str
    seed: int
    steps: int
    classifier: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    eval_every: int = 5000
    eval_episodes: int = 10
    checkpoint_every: int = 10000
    threshold: float | None = None
    tag: str = ""
    engine: str = DEFAULT_ENGINE
    refine: str = "off"
    refine_every: int = 2500
    queries: int = 100
    demos: str | None = None
    refine_options: dict[str, Any] = field(default_factory=dict)
    demo_ratio: float = 0.0
    demo_kinds: list[str] | None = None
    demo_episodes: int | None = None
    control: str = ""

    def __post_init__(self) -> None:
        get_task(self.task)
        ALGORITHMS.get(self.algo)
        get_engine(self.engine)
        reward = get_reward(self.reward)
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.threshold is not None and not (
            isinstance(self.threshold, (int, float)) and self.threshold > 0
        ):
            raise ConfigError(f"threshold must be a number > 0, got {self.threshold!r}")
        self._check_control()
        if self.control != "bc-only" and (not isinstance(self.steps, int)
                                          or isinstance(self.steps, bool) or self.steps <= 0):
            raise ConfigError(f"steps must be a positive integer, got {self.steps!r}")
        for name in ("eval_every", "eval_episodes", "checkpoint_every"):
            v = getattr(self, name)
            if not isinstance(v, int) or v <= 0:
                raise ConfigError(f"{name} must be a positive integer, got {v!r}")
        if reward.visual and not self.classifier:
            raise ConfigError(
                f"reward {self.reward!r} is visual: give a classifier checkpoint "
                f"(--classifier PATH)"
            )
        if self.tag and not all(c.isalnum() or c in "-_." for c in self.tag):
            raise ConfigError(f"tag must be letters, digits, '-', '_' or '.', got {self.tag!r}")
        if not reward.visual and self.classifier:
            raise ConfigError(f"reward {self.reward!r} is an oracle reward; it takes no classifier")
        check_refine_mode(self.refine)
        if self.refine != "off" and not reward.visual:
            raise ConfigError(
                f"refine {self.refine!r} refines a classifier: it needs a visual reward, and "
                f"{self.reward!r} is an oracle reward (use refine 'off')"
            )
        if not isinstance(self.refine_every, int) or self.refine_every <= 0:
            raise ConfigError(f"refine_every must be a positive integer, got {self.refine_every!r}")
        if not isinstance(self.queries, int) or isinstance(self.queries, bool) or self.queries < 0:
            raise ConfigError(f"queries must be an integer >= 0, got {self.queries!r}")
        self._check_refine_fields()
        if self.refine_options and self.refine == "off":
            raise ConfigError(f"refine options {self.refine_options!r} are for a refining run "
                              f"(refine vice or query); refine is 'off'")
        RefineSettings.from_options(self.refine_options)
        check_demo_ratio(self.demo_ratio)
        if self.demo_ratio and not ALGORITHMS.get(self.algo).off_policy:
            raise ConfigError(f"demo_ratio is for off-policy algorithms (ddpg, td3, sac), not "
                              f"{self.algo}: it has no replay buffer to mix demonstrations "
                              f"into")
        if self.demo_kinds is not None:
            check_demo_kinds(self.demo_kinds)
            if not self.demo_ratio:
                raise ConfigError(f"demo_kinds {self.demo_kinds!r} are for a run that learns "
                                  f"from demonstrations (demo_ratio > 0); demo_ratio is 0")
        if self.demo_episodes is not None and (
                not isinstance(self.demo_episodes, int) or isinstance(self.demo_episodes, bool)
                or self.demo_episodes < 1 or not self.demo_ratio):
            raise ConfigError(f"demo_episodes must be an integer >= 1 on a run that learns "
                              f"from demonstrations (demo_ratio > 0), got "
                              f"{self.demo_episodes!r} at demo_ratio {self.demo_ratio!r}")
        if self.demos is not None and not self.reads_demos:
            raise ConfigError("demos are for a refining run (refine vice or query) or one that "
                              "learns from demonstrations (demo_ratio > 0); neither is set")

    def _check_control(self) -> None:
        """A control is an arm of a demonstration run; ``bc-only`` trains no RL step, so it
        takes ``steps`` 0, the ``constant`` reward and no refinement."""
        if self.control == "":
            return
        if self.control not in CONTROLS:
            raise ConfigError(f"control must be one of {', '.join(CONTROLS)} (or none), got "
                              f"{self.control!r}")
        if not self.demo_ratio:
            raise ConfigError(f"control {self.control!r} is an arm of a run that learns from "
                              f"demonstrations: it needs demo_ratio > 0 (--demo-ratio R)")
        if self.control != "bc-only":
            return
        if self.steps != 0 or isinstance(self.steps, bool):
            raise ConfigError(f"control 'bc-only' evaluates the cloned actor with no RL step: "
                              f"steps must be 0, got {self.steps!r}")
        if self.reward != "constant" or self.refine != "off":
            raise ConfigError(f"control 'bc-only' reads no reward and refines nothing: give "
                              f"reward 'constant' and refine 'off', not {self.reward!r} and "
                              f"{self.refine!r}")

    @property
    def batch_demo_ratio(self) -> float:
        """The share of each batch drawn from the demonstrations: ``demo_ratio``, or 0 for
        a control arm (``no-demo-batch`` keeps the demonstrations for its cloned actor
        only)."""
        return 0.0 if self.control else float(self.demo_ratio)

    @property
    def reads_demos(self) -> bool:
        """Whether the run reads demonstrations: a refining run (its positives) or one that
        learns from them (``demo_ratio`` > 0)."""
        return self.refine != "off" or bool(self.demo_ratio)

    def _check_refine_fields(self) -> None:
        """``refine_every`` only on a refining run and ``queries`` only on a ``query`` run:
        a run that would ignore a value refuses it rather than record it."""
        defaults = {f.name: f.default for f in fields(self)}
        if self.refine == "off" and self.refine_every != defaults["refine_every"]:
            raise ConfigError(f"refine_every {self.refine_every!r} is for a refining run "
                              f"(refine vice or query); refine is 'off'")
        if self.refine != "query" and self.queries != defaults["queries"]:
            raise ConfigError(f"queries {self.queries!r} is the label budget of refine "
                              f"'query'; refine is {self.refine!r}")

    def hyperparams(self) -> dict[str, Any]:
        """The run's resolved hyperparameters: the packaged entries of its algorithm, task
        (and, learning from demonstrations, the demonstration entries on its engine), then
        its overrides (see :func:`visreward.agents.algos.hyperparams`)."""
        from visreward.agents.algos import BC_KEYS, hyperparams

        params = hyperparams(self.algo, self.task, self.overrides,
                             demos=bool(self.demo_ratio), engine=self.engine)
        if self.control:  # no BC term: it would act on demonstration rows there are none of
            given = [k for k in BC_KEYS if self.overrides.get(k)]
            if given:
                raise ConfigError(f"control {self.control!r} has no BC term: drop the "
                                  f"override(s) {' / '.join(given)}")
            for key in BC_KEYS:
                params.pop(key, None)
        return params

    @property
    def slug(self) -> str:
        return run_slug(self.task, self.algo, self.reward, self.seed, tag=self.tag,
                        refine=self.refine, demo_ratio=self.demo_ratio, control=self.control,
                        demo_episodes=self.demo_episodes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    ADDED_FIELDS = ("tag", "engine", "refine", "refine_every", "queries", "demos",
                    "refine_options", "demo_ratio", "demo_kinds", "demo_episodes", "control")
    """Fields added after the first release: :meth:`identity` leaves them out at their
    default, so that adding one does not make every stored run look stale."""

    def identity(self) -> dict[str, Any]:
        """What a run's result depends on (hashed by the study store): :meth:`to_dict` less
        later-added fields that still hold their default."""
        d = self.to_dict()
        defaults = {f.name: f.default_factory() if f.default is MISSING
                    and f.default_factory is not MISSING else f.default for f in fields(self)}
        for name in self.ADDED_FIELDS:
            if d.get(name) == defaults[name]:
                d.pop(name)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunSpec:
        return cls(**d)


def load_model(algo: str, path: Path, engine: str = DEFAULT_ENGINE, **kwargs: Any) -> Any:
    """An SB3 model from ``path``, or :class:`~visreward.errors.CheckpointError` naming the
    file when it is missing, truncated or not an SB3 model of ``algo``. Loading unpickles
    parts of the file: load only run folders you trust (see the README)."""
    from visreward.errors import CheckpointError

    if not path.exists():
        raise CheckpointError(f"model {str(path)!r} does not exist")
    try:
        return get_engine(engine).algo_class(algo).load(path, device=torch_device(), **kwargs)
    except VisrewardError:
        raise
    except Exception as exc:  # zipfile, pickle, torch, JAX and SB3 errors alike
        raise CheckpointError(
            f"model {str(path)!r} cannot be loaded as a {algo} model "
            f"({type(exc).__name__}: {exc}); is it truncated or from another algorithm?"
        ) from None


def load_run(run_dir: Path) -> tuple[RunSpec, Any]:
    """A finished run folder's spec (its ``config.json``) and final model (its
    ``model.zip``), or :class:`~visreward.errors.ConfigError` naming the folder when either
    file is missing. The model loads as :func:`load_model` does."""
    run_dir = Path(run_dir)
    if not (run_dir / "model.zip").exists() or not (run_dir / "config.json").exists():
        raise ConfigError(f"{str(run_dir)!r} holds no finished run (model.zip, config.json)")
    spec = RunSpec.from_dict(read_json(run_dir / "config.json")["spec"])
    return spec, load_model(spec.algo, run_dir / "model.zip", spec.engine)


FINAL_CLASSIFIER = "classifier.pt"
"""A refining run's final classifier version, in its run folder."""


def load_classifier(spec: RunSpec, run_dir: Path | None = None) -> FrameClassifier | None:
    """The run's classifier, checked against the run's task and camera, its inference engine
    built and warmed up (with the PyTorch thread count set at the time of the call). With
    ``run_dir``, a refining run's final version (``classifier.pt`` there) where it exists."""
    if spec.classifier is None:
        return None
    from visreward.classifiers import SuccessClassifier

    path = spec.classifier
    if run_dir is not None and spec.refine != "off" and (run_dir / FINAL_CLASSIFIER).exists():
        path = str(run_dir / FINAL_CLASSIFIER)
    clf = SuccessClassifier.load(path)
    task = get_task(spec.task)
    clf.check_compatible(task.name, None if task.camera is None else task.camera.to_dict(),
                         task.revision)
    if get_reward(spec.reward).head == "progress" and not clf.has_progress:
        raise ConfigError(
            f"reward {spec.reward!r} needs a classifier with a progress head "
            f"(tcnn), {spec.classifier!r} has none"
        )
    return clf.warm_up()


StartDraws = tuple[Sequence[StartPath], float, int, list[int], int]
"""One env's :class:`~visreward.agents.demo_starts.DemoStarts` arguments after the env:
paths, share, latest step, seed, fade."""


def env_factory(spec: RunSpec, render: bool | None = None,
                starts: StartDraws | None = None) -> Callable[[], gym.Env]:
    """A function making one monitored, flat-observation env of the run's task and reward;
    with ``starts``, some of its episodes start from demonstration states
    (:class:`~visreward.agents.demo_starts.DemoStarts`, below the reward)."""
    task = get_task(spec.task, threshold=spec.threshold)
    reward = get_reward(spec.reward)
    render = reward.visual if render is None else render
    if not render and reward.visual:
        reward = get_reward("dense")  # an oracle-only env (learning-curve evaluations)

    def make() -> gym.Env:
        env: gym.Env = task.make_env(render=render)
        if starts is not None:
            env = DemoStarts(env, *starts)
        env = TaskEnv(env, task, reward)
        if isinstance(env.observation_space, gym.spaces.Dict):
            env = gym.wrappers.FlattenObservation(env)
        return Monitor(env)

    return make


def _intervened(make: Callable[[], gym.Env], intervener: Intervener) -> Callable[[], gym.Env]:
    return lambda: Intervene(make(), intervener)


class VecScaleReward(VecEnvWrapper):
    """Multiplies the rewards by ``scale`` (the ``reward_scale`` hyperparameter); the
    Monitor inside records the unscaled episode returns."""

    def __init__(self, venv: VecEnv, scale: float) -> None:
        super().__init__(venv)
        self.scale = float(scale)

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        return obs, rewards * self.scale, dones, infos


def make_vec_env(
    spec: RunSpec, n_envs: int, classifier: FrameClassifier | None, subprocess: bool = False,
    reward_scale: float = 1.0, interveners: Sequence[Intervener] | None = None,
    starts: Sequence[StartDraws] | None = None,
) -> VecEnv:
    """The training ``VecEnv``; for visual rewards frames are scored in one batched forward
    (and kept in each step's ``info`` for a ``query`` refinement's labeller); rewards times
    ``reward_scale``. ``interveners``: one per env, who may take over its episodes
    (:class:`~visreward.agents.interventions.Intervene`); ``starts``: one per env, the
    demonstration starts' arguments (:class:`~visreward.agents.demo_starts.DemoStarts`)."""
    draws: Sequence[StartDraws | None] = starts if starts is not None else [None] * n_envs
    fns = [env_factory(spec, starts=d) for d in draws]
    if interveners is not None:
        fns = [_intervened(fn, iv) for fn, iv in zip(fns, interveners, strict=True)]
    venv: VecEnv = SubprocVecEnv(fns) if subprocess and n_envs > 1 else DummyVecEnv(fns)
    if get_reward(spec.reward).visual:
        assert classifier is not None
        venv = VecVisualReward(venv, classifier, spec.reward, keep_frames=spec.refine == "query")
    if reward_scale != 1:
        venv = VecScaleReward(venv, reward_scale)
    return venv
