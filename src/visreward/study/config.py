"""Study configuration: a YAML file (or a shipped preset), validated on load.

Every bad key or value is named in one :class:`~visreward.errors.ConfigError` before any
work starts. Presets ship in ``visreward/configs/studies/<name>.yaml``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from visreward.errors import ConfigError, UnknownNameError

PRESETS = ("quick", "reduced", "paper", "robot", "robot-fetch", "robot-fetch-close",
           "robot-fetch-close-v2", "robot-fetch-v3", "robot-pusher", "robot-pusher-v2",
           "robot-reacher", "robot-reacher-close", "robot-reacher-close-v2", "robot-reacher-v3")
BACKENDS = ("local", "ray")


@dataclass(frozen=True)
class StudyConfig:
    """A grid of tasks x algorithms x rewards x seeds and what it needs.

    Attributes:
        name: the study's name.
        tasks, algorithms, rewards: registry names.
        seeds: agent seeds.
        steps: environment steps per task (``{task: steps}``).
        eval_episodes: test episodes per trained agent (paper: 1000).
        curve_every: environment steps between learning-curve points.
        curve_episodes: oracle episodes per learning-curve point.
        checkpoint_every: steps between agent checkpoints.
        classifiers: architectures trained and scored on every task (Table 2).
        reward_classifiers: the architectures whose probability is the visual reward: every
            visual run is trained once per architecture (a grid axis; the first is the
            primary one of Tables 4 and 5, the others feed the CNN vs T-CNN downstream
            comparison). Each must be one of ``classifiers``.
        demos_train: expert episodes per task in the training demonstrations (seeds 0, 1,
            ...): the frames the classifiers train on and, for runs with ``demo_ratio`` > 0
            or refinement, the demonstrations they read (paper: 10). The extra episodes
            below are added to this set only.
        demos_test: expert episodes per task in the test demonstrations (seeds from
            1,000,000, disjoint from the training ones), on which every classifier is scored
            for Table 2 (paper: 10); experts only, never the extra episodes.
        demos_wander: extra episodes of random actions held 10 steps each (the robot
            travels to its workspace's edges), added as negatives like demos_random.
        demos_slow: extra slow-expert episodes (the expert's actions scaled down: the same
            approach over more frames), which give ``progress_target: completion`` its
            graded frames; 0 in the paper.
        expert_options: per task, the keywords its scripted expert is built with for
            every recorded episode (:meth:`visreward.tasks.Task.make_expert`), e.g.
            ``{pusher-close: {corner: 1}}`` holds Pusher's expert to one corner of its wrist
            (demonstrations of one pose per start, docs/results/pusher.md); the demos'
            digests include them, so a change records the demos again.
        demos_random: extra episodes of uniformly random actions (a fresh action every
            step) in the training demonstrations; the oracle labels their frames, nearly all
            negatives (the robot jitters about its start); 0 in the paper.
        demos_noisy: extra noisy-expert episodes in the training demonstrations (the
            scripted expert with Gaussian action noise, std 0.5 of half the action range);
            the oracle labels their frames, near-misses and some successes; 0 in the paper.
            Neither these nor random episodes are learner transitions unless ``demo_kinds``
            names them.
        classifier_train: options passed to ``train_classifier`` (epochs, ...).
        overrides: hyperparameter overrides per algorithm (``{algo: {key: value}}``).
        backend: "local" or "ray".
        workers: parallel runs (local).
        resources: per run, ``num_cpus`` and ``num_gpus`` (Ray).
        max_retries: Ray retries of a run whose worker or node died.
        engine: the library that trains every run, ``sb3`` (PyTorch) or ``sbx`` (JAX).
        plugins: modules of one's own (names, or ``.py`` paths taken from the current folder)
            that register tasks and the like (:mod:`visreward.plugins`); imported before the
            other names are checked, and in every worker.
        refine: refinement modes (:mod:`visreward.refine`), a grid axis of the visual runs
            (each refines the head its reward reads): ``[off]`` (the paper's), or e.g.
            ``[off, vice, query]`` to train each such run once per mode.
        refine_every: environment steps between refinement rounds.
        queries: the label budget of each ``query`` run.
        refine_options: refinement settings of every refining run that differ from the
            defaults (:class:`visreward.refine.RefineSettings`), e.g. ``{updates: 200}``.
        demo_ratio: shares of each batch drawn from the training demonstrations'
            transitions (:mod:`visreward.agents.demo_buffer`), a grid axis of the off-policy
            runs: ``[0]`` (the paper's), or e.g. ``[0, 0.5]`` to train each such run without
            and with demonstrations in the learner (on-policy runs only at 0).
        demo_kinds: the episode kinds those transitions come from (default: expert and
            slow-expert).
        demo_rewards: the rewards whose runs take the ``demo_ratio`` axis (default: all);
            the others train at ratio 0 only (e.g. the dense oracle as a reference).
        demo_episodes: the learner takes the first N training-demonstration episodes of
            ``demo_kinds`` only (``None``: all of them); the classifier still trains on
            every episode. The regimes that cloning cannot copy: fewer demonstrations.
        controls: the control arms beside every demonstration run (ratio > 0, off-policy
            algorithms), each trained per task x algorithm x ratio x seed with the same
            demonstrations and recipe: ``constant`` (the reward -1 on every step: no
            signal), ``bc-only`` (the recipe's cloned actor evaluated with no RL step) and
            ``no-demo-batch`` (per reward that takes the ratio: its recipe without
            demonstration rows in the batch and without the BC term, the one-change
            ablation). The report's "does the reward matter" table compares each reward
            with them. A study of the controls alone lists no ``rewards`` (``[]``) and needs
            no ``classifiers`` then.
        control_rewards: the rewards that get a ``no-demo-batch`` arm (default: every
            reward that takes the ``demo_ratio`` axis).
    """

    name: str
    tasks: tuple[str, ...]
    algorithms: tuple[str, ...]
    rewards: tuple[str, ...]
    seeds: tuple[int, ...]
    steps: dict[str, int]
    eval_episodes: int = 1000
    curve_every: int = 10000
    curve_episodes: int = 10
    checkpoint_every: int = 20000
    classifiers: tuple[str, ...] = ("cnn", "tcnn")
    reward_classifiers: tuple[str, ...] = ("tcnn",)
    demos_train: int = 10
    demos_test: int = 10
    demos_random: int = 0
    demos_noisy: int = 0
    demos_wander: int = 0
    demos_slow: int = 0
    expert_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    classifier_train: dict[str, Any] = field(default_factory=dict)
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    backend: str = "local"
    workers: int = 1
    resources: dict[str, float] = field(default_factory=lambda: {"num_cpus": 1, "num_gpus": 0})
    max_retries: int = 2
    engine: str = "sb3"
    plugins: tuple[str, ...] = ()
    refine: tuple[str, ...] = ("off",)
    refine_every: int = 2500
    queries: int = 100
    refine_options: dict[str, Any] = field(default_factory=dict)
    demo_ratio: tuple[float, ...] = (0.0,)
    demo_kinds: tuple[str, ...] | None = None
    demo_rewards: tuple[str, ...] | None = None
    demo_episodes: int | None = None
    controls: tuple[str, ...] = ()
    control_rewards: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        """Validate every field; one :class:`ConfigError` names every bad value."""
        errors = _check(self)
        if errors:
            raise ConfigError("invalid study config:\n  - " + "\n  - ".join(errors))

    def to_dict(self) -> dict[str, Any]:
        return json.loads(json.dumps(asdict(self)))


NAME_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _names(key: str, vals: Any, reg: Any) -> list[str]:
    """Errors for a list of registry names (each unknown one with the closest valid one)."""
    from visreward.errors import UnknownNameError

    if not isinstance(vals, (list, tuple)) or not vals:
        return [f"{key} must be a non-empty list, got {vals!r}"]
    out = []
    for v in vals:
        if v not in reg:
            out.append(f"{key}: {UnknownNameError(reg.kind, str(v), reg)}")
    if len(set(map(str, vals))) != len(vals):
        out.append(f"{key} must not repeat a name, got {list(vals)!r}")
    return out


def _ratios(c: StudyConfig) -> tuple[Any, ...]:
    """The study's ``demo_ratio`` values as given (none when it is not a list)."""
    return tuple(c.demo_ratio) if isinstance(c.demo_ratio, (list, tuple)) else ()


def _check_overrides(c: StudyConfig) -> list[str]:
    """Each algorithm's overrides: their keys and values alone, then, where the study has
    demonstration runs, on top of each task's demonstration recipe (a key that needs
    another, e.g. ``bc_decay_steps`` a BC term, may find it there)."""
    from visreward.agents.algos import ALGORITHMS, check_hyperparams, hyperparams
    from visreward.tasks import TASKS

    ov, engine = c.overrides, c.engine
    if not isinstance(ov, dict) or not all(isinstance(v, dict) for v in ov.values()):
        return [f"overrides must map algorithm -> {{key: value}}, got {ov!r}"]
    demos = any(isinstance(r, (int, float)) and r > 0 for r in _ratios(c))
    tasks = [t for t in c.tasks if isinstance(t, str) and t in TASKS] if demos else []
    out = []
    for algo, params in ov.items():
        if algo not in ALGORITHMS:
            out.append(f"overrides: {UnknownNameError(ALGORITHMS.kind, str(algo), ALGORITHMS)}")
            continue
        try:
            check_hyperparams(algo, params, engine, alone=True)
            for task in tasks:
                check_hyperparams(algo, hyperparams(algo, task, params, demos=True,
                                                    engine=engine), engine)
        except ConfigError as exc:
            out.append(f"overrides[{algo!r}]: {exc}")
    return out


def _check_plugins(plugins: Any) -> list[str]:
    """Errors for ``plugins``, which are imported here (an import error is named)."""
    from visreward.errors import PluginError
    from visreward.plugins import load_plugins

    if not isinstance(plugins, (list, tuple)) or not all(isinstance(p, str) for p in plugins):
        return [f"plugins must be a list of module names or .py paths, got {plugins!r}"]
    try:
        load_plugins(plugins, source="study config")
    except PluginError as exc:
        return [f"plugins: {exc}"]
    return []


def _check(c: StudyConfig) -> list[str]:
    errors: list[str] = _check_plugins(c.plugins)  # first: they may register tasks
    return (errors + _check_grid(c) + _check_budgets(c) + _check_training(c)
            + _check_refinement(c) + _check_demo_axis(c.demo_ratio, c.demo_kinds)
            + _check_demo_rewards(c) + _check_controls(c) + _check_expert_options(c))


def _check_expert_options(c: StudyConfig) -> list[str]:
    """Each task's expert options: a task of the study's, options its expert takes."""
    from visreward.tasks import get_task

    if not isinstance(c.expert_options, dict):
        return [f"expert_options must map a task to its expert's options, "
                f"got {c.expert_options!r}"]
    tasks = list(c.tasks) if isinstance(c.tasks, (list, tuple)) else []
    errors = []
    for task, options in c.expert_options.items():
        if task not in tasks:
            errors.append(f"expert_options: {task!r} is not one of tasks {tasks}")
            continue
        try:
            get_task(task).make_expert(options)
        except (ConfigError, UnknownNameError) as exc:
            errors.append(f"expert_options: {exc}")
    return errors


def _check_grid(c: StudyConfig) -> list[str]:
    """The name and the grid's axes: tasks, algorithms, rewards, classifiers, seeds."""
    from visreward.agents.algos import ALGORITHMS
    from visreward.classifiers import ARCHITECTURES
    from visreward.rewards import REWARDS
    from visreward.tasks import TASKS

    errors: list[str] = []
    if not isinstance(c.name, str) or not c.name or c.name.startswith(".") or not set(
        c.name
    ) <= NAME_CHARS:
        errors.append(
            f"name must be letters, digits, '-', '_' or '.' (not first), as it names the "
            f"folder studies/<name>; got {c.name!r}"
        )
    errors += _names("tasks", c.tasks, TASKS)
    errors += _names("algorithms", c.algorithms, ALGORITHMS)
    controls_only = c.rewards == () and bool(c.controls)  # a study of the controls alone
    if not controls_only:
        errors += _names("rewards", c.rewards, REWARDS)
    if c.classifiers != () or _any_visual(c.rewards):
        errors += _names("classifiers", c.classifiers, ARCHITECTURES)
    seeds = c.seeds
    if not (isinstance(seeds, (list, tuple)) and seeds and all(_is_int(s) for s in seeds)):
        errors.append(f"seeds must be a non-empty list of integers, got {seeds!r}")
    else:
        if any(s < 0 for s in seeds):
            errors.append(f"seeds must be integers >= 0, got {list(seeds)!r}")
        if len(set(seeds)) != len(seeds):
            errors.append(f"seeds must not repeat (each seed is one run), got {list(seeds)!r}")
    return errors


def _any_visual(rewards: Any) -> bool:
    """Whether ``rewards`` (a list of names, maybe unknown ones) holds a visual reward."""
    from visreward.rewards import REWARDS

    names = rewards if isinstance(rewards, (list, tuple)) else ()
    return any(REWARDS.get(r).visual for r in names if r in REWARDS)


def _check_budgets(c: StudyConfig) -> list[str]:
    """Steps per task, episode counts, intervals and workers."""
    errors: list[str] = []
    if not isinstance(c.steps, dict):
        errors.append(f"steps must map task -> steps, got {c.steps!r}")
    else:
        for t in c.tasks if isinstance(c.tasks, (list, tuple)) else ():
            if t not in c.steps:
                errors.append(f"steps: no budget for task {t!r}")
        for t, n in c.steps.items():
            if not _is_int(n) or n <= 0:
                errors.append(f"steps[{t!r}] must be a positive integer, got {n!r}")
    for key in ("eval_episodes", "curve_every", "curve_episodes", "checkpoint_every",
                "demos_train", "demos_test", "workers"):
        v = getattr(c, key)
        if not _is_int(v) or v < 1:
            errors.append(f"{key} must be a positive integer, got {v!r}")
    for key in ("demos_random", "demos_noisy", "demos_wander", "demos_slow", "max_retries"):
        v = getattr(c, key)
        if not _is_int(v) or v < 0:
            errors.append(f"{key} must be an integer >= 0, got {v!r}")
    return errors


def _check_training(c: StudyConfig) -> list[str]:
    """The engine and hyperparameter overrides, the backend and its resources, the reward
    classifiers and their training options."""
    from visreward.agents.engines import ENGINES

    errors: list[str] = []
    if c.engine not in ENGINES:
        errors.append(f"engine: {UnknownNameError(ENGINES.kind, str(c.engine), ENGINES)}")
    else:
        errors += _check_overrides(c)
    if c.backend not in BACKENDS:
        errors.append(f"backend must be one of {', '.join(BACKENDS)}, got {c.backend!r}")
    rcs, trained = c.reward_classifiers, c.classifiers
    if trained == () and not _any_visual(c.rewards):
        pass  # no classifier, no visual run: nothing reads reward_classifiers
    elif not isinstance(rcs, (list, tuple)) or not rcs or len(set(map(str, rcs))) != len(rcs):
        errors.append(f"reward_classifiers must be a non-empty list without repeats, got {rcs!r}")
    else:
        for rc in rcs:
            if rc not in trained:
                errors.append(
                    f"reward_classifiers: {rc!r} is not trained; it must be one of "
                    f"classifiers {list(trained)}"
                )
    if not isinstance(c.classifier_train, dict):
        errors.append(f"classifier_train must be a mapping, got {c.classifier_train!r}")
    res = c.resources
    if not isinstance(res, dict) or set(res) - {"num_cpus", "num_gpus"}:
        errors.append(f"resources takes num_cpus and num_gpus, got {res!r}")
    return errors


def _check_refinement(c: StudyConfig) -> list[str]:
    from visreward.refine import REFINE_MODES, RefineSettings

    errors: list[str] = []
    if not isinstance(c.refine, (list, tuple)) or not c.refine:
        errors.append(f"refine must be a non-empty list of modes, got {c.refine!r}")
    else:
        for mode in c.refine:
            if mode not in REFINE_MODES:
                errors.append(f"refine: {UnknownNameError('refine mode', str(mode), REFINE_MODES)}")
        if len(set(map(str, c.refine))) != len(c.refine):
            errors.append(f"refine must not repeat a mode, got {list(c.refine)!r}")
    if not _is_int(c.refine_every) or c.refine_every < 1:
        errors.append(f"refine_every must be a positive integer, got {c.refine_every!r}")
    if not _is_int(c.queries) or c.queries < 0:
        errors.append(f"queries must be an integer >= 0, got {c.queries!r}")
    try:
        RefineSettings.from_options(c.refine_options)
    except ConfigError as exc:
        errors.append(str(exc))
    return errors


def _check_demo_rewards(c: StudyConfig) -> list[str]:
    from visreward.rewards import REWARDS

    if c.demo_rewards is None:
        return []
    return _names("demo_rewards", c.demo_rewards, REWARDS) + [
        f"demo_rewards: {r!r} is not one of rewards {list(c.rewards)}"
        for r in c.demo_rewards if r in REWARDS and r not in c.rewards]


def study_controls() -> tuple[str, ...]:
    """``controls`` values: the control rewards (``constant``) and the run controls of
    :data:`visreward.agents.spec.CONTROLS` (imported here, not at start-up)."""
    from visreward.agents.spec import CONTROLS
    from visreward.rewards import CONTROL_REWARDS

    return (*CONTROL_REWARDS, *CONTROLS)


def _check_controls(c: StudyConfig) -> list[str]:
    """Controls need demonstration runs to stand beside; ``constant`` is not also a reward
    of the grid; ``demo_episodes`` is a count >= 1."""
    errors: list[str] = []
    n = c.demo_episodes
    if n is not None and (not _is_int(n) or n < 1):
        errors.append(f"demo_episodes must be an integer >= 1 or null, got {n!r}")
    ctl, allowed = c.controls, study_controls()
    if not isinstance(ctl, (list, tuple)):
        return [*errors, f"controls must be a list of {', '.join(allowed)}, got {ctl!r}"]
    bad = [x for x in ctl if x not in allowed]
    if bad:
        errors.append(f"controls {bad} are not controls; allowed: {', '.join(allowed)}")
    if len(set(map(str, ctl))) != len(ctl):
        errors.append(f"controls must not repeat one, got {list(ctl)!r}")
    ratios = _ratios(c)
    if (ctl or n is not None) and not any(r for r in ratios):
        errors.append("controls and demo_episodes stand beside demonstration runs: demo_ratio "
                      f"needs a ratio > 0, got {list(ratios)!r}")
    if "constant" in ctl and "constant" in (c.rewards or ()):
        errors.append("constant is both a reward and a control: list it in one of them")
    if c.control_rewards is not None:
        from visreward.rewards import REWARDS

        errors += _names("control_rewards", c.control_rewards, REWARDS)
        errors += [f"control_rewards: {r!r} is not one of rewards {list(c.rewards)}"
                   for r in c.control_rewards if r in REWARDS and r not in c.rewards]
        if "no-demo-batch" not in ctl:
            errors.append("control_rewards name the rewards of the no-demo-batch control, "
                          "which controls does not list")
    return errors


def _check_demo_axis(ratios: Any, kinds: Any) -> list[str]:
    from visreward.agents.demo_buffer import check_demo_kinds, check_demo_ratio

    if not isinstance(ratios, (list, tuple)) or not ratios:
        return [f"demo_ratio must be a non-empty list of ratios, got {ratios!r}"]
    errors = []
    for r in ratios:
        try:
            check_demo_ratio(r)
        except ConfigError as exc:
            errors.append(str(exc))
    if len(set(ratios)) != len(ratios):
        errors.append(f"demo_ratio must not repeat a ratio, got {list(ratios)!r}")
    if kinds is not None:
        try:
            check_demo_kinds(kinds)
        except ConfigError as exc:
            errors.append(str(exc))
    return errors


def parse_config(d: Any, source: str = "<dict>") -> StudyConfig:
    """A :class:`StudyConfig` from a mapping (a parsed YAML file); unknown and missing keys
    and every bad value are named in one :class:`ConfigError` that names ``source``."""
    import difflib

    if not isinstance(d, dict):
        raise ConfigError(f"{source}: a study config must be a mapping, got {type(d).__name__}")
    errors: list[str] = []
    known = set(StudyConfig.__dataclass_fields__)
    for k in d:
        if k not in known:
            close = difflib.get_close_matches(str(k), known, n=1)
            errors.append(
                f"unknown key {k!r}" + (f" (did you mean {close[0]!r}?)" if close else "")
            )
    for key in ("name", "tasks", "algorithms", "rewards", "seeds", "steps"):
        if key not in d:
            errors.append(f"missing key {key!r}")
    kwargs = {k: v for k, v in d.items() if k in known}
    for key in ("tasks", "algorithms", "rewards", "seeds", "classifiers", "reward_classifiers",
                "plugins", "refine", "demo_ratio", "demo_kinds", "demo_rewards", "controls",
                "control_rewards"):
        if isinstance(kwargs.get(key), list):
            kwargs[key] = tuple(kwargs[key])
    if isinstance(kwargs.get("demo_ratio"), (int, float)):
        kwargs["demo_ratio"] = (kwargs["demo_ratio"],)  # one ratio
    refine = kwargs.get("refine")
    if isinstance(refine, (str, bool)):
        refine = kwargs["refine"] = (refine,)  # one mode
    if isinstance(refine, tuple):  # YAML 1.1 reads a bare `off` as false
        kwargs["refine"] = tuple("off" if m is False else m for m in refine)
    plugins = kwargs.get("plugins")
    if isinstance(plugins, tuple) and all(isinstance(p, str) for p in plugins):
        from visreward.plugins import canonical

        kwargs["plugins"] = tuple(canonical(p) for p in plugins)  # a .py path made absolute
    cfg = None
    if not any(e.startswith("missing key") for e in errors):
        try:
            cfg = StudyConfig(**kwargs)
        except ConfigError as exc:
            errors += str(exc).split("\n  - ")[1:]
    if errors or cfg is None:
        raise ConfigError(f"{source}: invalid study config:\n  - " + "\n  - ".join(errors))
    return cfg


def apply_overrides(d: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``d`` with ``overrides`` applied, ``d`` unchanged. A plain key replaces that key's
    value; a dotted key (``overrides.sac.gamma``) sets one entry inside the nested mappings
    it names, creating those that are missing, and keeps their other entries."""
    out = dict(d)
    for key, value in overrides.items():
        *path, leaf = key.split(".")
        if not leaf or not all(path):
            raise ConfigError(f"override key {key!r} has an empty part: use key or a.b.c")
        node = out
        for i, part in enumerate(path):
            child = node.get(part, {})
            if not isinstance(child, dict):
                raise ConfigError(f"override {key!r}: {'.'.join(path[:i + 1])} is "
                                  f"{child!r}, not a mapping of entries")
            node[part] = dict(child)
            node = node[part]
        node[leaf] = value
    return out


def load_config(name_or_path: str, overrides: dict[str, Any] | None = None) -> StudyConfig:
    """A preset name (``quick``, ``reduced``, ``paper``) or a YAML path, plus overrides
    (:func:`apply_overrides`: a dotted key sets one nested entry)."""
    path = Path(name_or_path)
    if name_or_path in PRESETS:
        text = resources.files("visreward").joinpath(f"configs/studies/{name_or_path}.yaml")
        raw, source = text.read_text(), f"preset {name_or_path!r}"
    elif path.is_file():
        raw, source = path.read_text(), str(path)
    else:
        raise ConfigError(
            f"study config {name_or_path!r} is neither a preset "
            f"({', '.join(PRESETS)}) nor an existing YAML file"
        )
    try:
        d = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {exc}") from None
    if isinstance(d, dict) and overrides:
        d = apply_overrides(d, overrides)
    return parse_config(d, source)
