"""Hyperparameters from YAML for the registered algorithms (DDPG, TD3, SAC, PPO).

Hyperparameters live in one YAML per algorithm (``configs/hyperparams/<algo>.yaml``),
keyed by task with a ``default`` entry; ``key=value`` overrides from the command line are
parsed with ``yaml.safe_load`` (never ``eval``).
"""

from __future__ import annotations

import contextlib
import copy
import warnings
from importlib import resources
from typing import Any

import numpy as np
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

from visreward.agents.demo_starts import START_KEYS
from visreward.agents.engines import ALGORITHMS, DEFAULT_ENGINE, get_engine
from visreward.devices import torch_device
from visreward.errors import ConfigError

ACTION_NOISE: dict[str, Any] = {
    "normal": NormalActionNoise,
    "ou": OrnsteinUhlenbeckActionNoise,
}
"""``action_noise`` values: exploration noise of scale ``action_noise_std`` (off-policy)."""

# keys consumed by visreward rather than passed to the SB3 constructor
INTERVENE_KEYS = ("intervene_episodes", "intervene_share", "intervene_after")
"""Interventions as in HIL-SERL (:mod:`visreward.agents.interventions`)."""
_OWN_KEYS = {"n_envs", "vec_env", "action_noise", "action_noise_std", "reward_scale",
             "bc_weight", "bc_qfilter", "bc_decay_steps", "bc_on_mean", "bc_pretrain_steps",
             "critic_pretrain_steps", "critic_subset", *INTERVENE_KEYS, *START_KEYS}
"""``reward_scale``: the training rewards are multiplied by it (not the learning curve's
oracle returns, nor the evaluation's). ``bc_weight`` (> 0) and ``bc_qfilter``: a
behaviour-cloning term on the demonstration rows of the actor's batch (SAC, TD3 on SBX, with
``demo_ratio`` > 0; :mod:`visreward.agents.bc`); ``bc_decay_steps``: its weight falls
linearly to 0 at that step (0: it stays); ``bc_on_mean``: the term compares the actor's
mean action (SAC's mode), not its sample, so that it leaves the spread to SAC's entropy
term. ``bc_pretrain_steps``: gradient steps of
behaviour cloning on the demonstrations before RL (the same engine and algorithm).
``critic_pretrain_steps``: updates of the critic on the demonstrations alone after that
(SAC on SBX; :func:`visreward.agents.bc.pretrain_critic`). ``critic_subset`` M >= 2: REDQ's
critic (SAC on SBX, M <= ``policy_kwargs``' ``n_critics``): TD targets from the minimum of M
target critics drawn per update, the actor's Q their mean (:mod:`visreward.agents.bc`).
``intervene_*``: the scripted expert takes over some early episodes
(:mod:`visreward.agents.interventions`; off-policy runs with ``demo_ratio`` > 0).
``demo_start_*``: some training episodes start from demonstration states
(:mod:`visreward.agents.demo_starts`; runs with ``demo_ratio`` > 0)."""
BC_KEYS = ("bc_weight", "bc_qfilter", "bc_decay_steps", "bc_on_mean")
"""The keys of the BC term (attributes of the model, saved with it); a run with no BC term
(a control) has none of them."""
BC_ALGOS = ("sac", "td3")
"""The algorithms with a BC term and BC pretraining (on SBX: :mod:`visreward.agents.bc`)."""
VEC_ENVS = ("dummy", "subproc")
"""``vec_env`` values: the envs step in the training process, or each in its own."""


def parse_overrides(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``["learning_rate=1e-3", "policy_kwargs={net_arch: [64]}"]`` -> dict (safe YAML)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"override {item!r} is not of the form key=value")
        try:
            parsed = yaml.safe_load(value)
            if isinstance(parsed, str):  # YAML 1.1 reads "1e-3" as a string
                with contextlib.suppress(ValueError):
                    parsed = float(parsed) if any(c in parsed for c in ".eE") else int(parsed)
            out[key.strip()] = parsed
        except yaml.YAMLError as exc:
            raise ConfigError(f"override {item!r}: value is not valid YAML ({exc})") from None
    return out


def hyperparams(algo: str, task: str, overrides: dict[str, Any] | None = None, *,
                demos: bool = False, engine: str = DEFAULT_ENGINE) -> dict[str, Any]:
    """The algorithm's defaults, updated by the task's entry, then by ``overrides``. A
    task variant (``Task.hyperparams_task``) uses the entry of the task it varies.

    With ``demos`` (a run that learns from demonstrations, ``demo_ratio`` > 0) the entries
    ``default+demos``, ``<task>+demos`` and ``<task>+demos@<engine>`` follow the task's, in
    that order, where they exist: the recipe measured for such runs (an ``@engine`` entry
    holds keys only that engine implements, e.g. SBX's critic ``layer_norm``)."""
    from visreward.tasks import TASKS

    ALGORITHMS.get(algo)
    text = resources.files("visreward").joinpath(f"configs/hyperparams/{algo}.yaml").read_text()
    table = yaml.safe_load(text) or {}
    entry = (TASKS.get(task).hyperparams_task if task in TASKS else None) or task
    names = ["default", entry]
    if demos:
        names += ["default+demos", f"{entry}+demos", f"{entry}+demos@{engine}"]
    params: dict[str, Any] = {}
    for name in names:
        params.update(copy.deepcopy(table.get(name) or {}))
    params.update(overrides or {})
    return params


def check_hyperparams(algo: str, params: dict[str, Any], engine: str = DEFAULT_ENGINE, *,
                      alone: bool = False) -> None:
    """Name every key the algorithm's constructor on ``engine`` does not take, or takes but
    does not implement (before any work starts). ``alone``: ``params`` are overrides, to be
    applied on top of packaged entries, so a key that needs another (``bc_qfilter``,
    ``bc_decay_steps``: ``bc_weight``) is checked by its value alone."""
    import difflib
    import inspect

    eng = get_engine(engine)
    cls = eng.algo_class(algo)
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "env"}
    allowed |= _OWN_KEYS
    bad = [k for k in params if eng.renames.get(k, k) not in allowed]
    noise = params.get("action_noise")
    if noise is not None and noise not in ACTION_NOISE:
        raise ConfigError(
            f"action_noise must be one of {', '.join(ACTION_NOISE)} or null, got {noise!r}"
        )
    if noise is not None and not ALGORITHMS.get(algo).off_policy:
        raise ConfigError(f"action_noise is for off-policy algorithms, not {algo}")
    vec_kind = params.get("vec_env", "dummy")
    if vec_kind not in VEC_ENVS:
        raise ConfigError(f"vec_env must be one of {', '.join(map(repr, VEC_ENVS))}, "
                          f"got {vec_kind!r}")
    for key, default in (("action_noise_std", 0.1), ("reward_scale", 1)):
        v = params.get(key, default)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
            raise ConfigError(f"{key} must be a number > 0, got {v!r}")
    _check_bc(algo, params, engine, alone)
    _check_critic_subset(algo, params, engine, alone)
    _check_interventions(algo, params)
    _check_n_steps(algo, params)
    if bad:
        hints = []
        for k in bad:
            close = difflib.get_close_matches(k, allowed, n=1)
            hints.append(f"{k!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        where = f" on engine {engine!r}" if engine != DEFAULT_ENGINE else ""
        raise ConfigError(f"unknown {algo} hyperparameter(s){where}: {', '.join(hints)}")
    eng.translate(algo, params)


def _check_bc(algo: str, params: dict[str, Any], engine: str, alone: bool = False) -> None:
    w = params.get("bc_weight", 0)
    if not isinstance(w, (int, float)) or isinstance(w, bool) or w < 0:
        raise ConfigError(f"bc_weight must be a number >= 0, got {w!r}")
    has_term = w or (alone and "bc_weight" not in params)  # alone: an entry may give it
    for key, what in (("bc_qfilter", "filters"), ("bc_on_mean", "shapes")):
        flag = params.get(key, False)
        if not isinstance(flag, bool):
            raise ConfigError(f"{key} must be true or false, got {flag!r}")
        if flag and not has_term:
            raise ConfigError(f"{key} {what} the BC term, and bc_weight is 0 (no BC term): "
                              f"set bc_weight > 0 or drop {key}")
    flags = params.get("bc_qfilter", False) or params.get("bc_on_mean", False)
    d = _count(params, "bc_decay_steps")
    if d and not has_term:
        raise ConfigError(f"bc_decay_steps={d} decays the BC term, and bc_weight is 0 (no BC "
                          f"term): set bc_weight > 0 or drop bc_decay_steps")
    n = _count(params, "bc_pretrain_steps")
    if (w or flags or d or n) and (engine != "sbx" or algo not in BC_ALGOS):
        raise ConfigError(f"bc_weight, bc_qfilter, bc_decay_steps, bc_on_mean and "
                          f"bc_pretrain_steps are implemented for "
                          f"{' and '.join(BC_ALGOS)} on engine 'sbx', not {algo} on {engine!r}")
    _sac_on_sbx("critic_pretrain_steps", _count(params, "critic_pretrain_steps"), algo, engine)


def _sac_on_sbx(key: str, value: int, algo: str, engine: str) -> None:
    """A key implemented for SAC on SBX alone, refused elsewhere when ``value`` is set."""
    if value and (engine != "sbx" or algo != "sac"):
        raise ConfigError(f"{key}={value} is implemented for sac on engine 'sbx', "
                          f"not {algo} on {engine!r}")


def _check_critic_subset(algo: str, params: dict[str, Any], engine: str,
                         alone: bool = False) -> None:
    m = _count(params, "critic_subset")
    if not m:
        return
    _sac_on_sbx("critic_subset", m, algo, engine)
    n = (params.get("policy_kwargs") or {}).get("n_critics", 2)
    if alone and "policy_kwargs" not in params:  # an entry may give n_critics
        n = max(n, m)
    if not 2 <= m <= n:
        raise ConfigError(f"critic_subset={m} must be between 2 and policy_kwargs' "
                          f"n_critics ({n}): the TD target's minimum over that many of them")


def _count(params: dict[str, Any], key: str) -> int:
    """``params[key]`` (default 0), refused unless an integer >= 0."""
    n = params.get(key, 0)
    if not isinstance(n, int) or isinstance(n, bool) or n < 0:
        raise ConfigError(f"{key} must be an integer >= 0, got {n!r}")
    return n


def _check_interventions(algo: str, params: dict[str, Any]) -> None:
    episodes = _count(params, "intervene_episodes")
    share = params.get("intervene_share", 1.0)
    if not isinstance(share, (int, float)) or isinstance(share, bool) or not 0 < share <= 1:
        raise ConfigError(f"intervene_share must be a number in (0, 1], got {share!r}")
    _count(params, "intervene_after")
    if episodes and not ALGORITHMS.get(algo).off_policy:
        raise ConfigError(f"interventions join the demonstration buffer of an off-policy "
                          f"run, not {algo}'s")


def _check_n_steps(algo: str, params: dict[str, Any]) -> None:
    if not ALGORITHMS.get(algo).off_policy:
        return  # PPO's n_steps is its rollout's length, SB3's own check
    n = params.get("n_steps", 1)
    episodes = params.get("intervene_episodes", 0)
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ConfigError(f"n_steps must be an integer >= 1, got {n!r}")
    if n > 1 and episodes:
        raise ConfigError(f"n_steps={n} with intervene_episodes: an intervention row's "
                          f"episode is not kept in the demonstrations, so its n-step return "
                          f"is not known; use n_steps 1 or no interventions")


def model_class(algo: str, engine: str, params: dict[str, Any]) -> Any:
    """The class a run of ``algo`` on ``engine`` with ``params`` trains and loads: the
    engine's, or :class:`visreward.agents.bc.BCSAC` / ``BCTD3`` when ``bc_weight`` > 0 (and
    ``BCSAC`` when ``critic_subset`` is set)."""
    if params.get("bc_weight", 0) or params.get("critic_subset", 0):
        from visreward.agents.bc import BCSAC, BCTD3

        return {"sac": BCSAC, "td3": BCTD3}[algo]
    return get_engine(engine).algo_class(algo)


def build_model(
    algo: str,
    env: Any,
    params: dict[str, Any],
    seed: int,
    tensorboard_log: str | None = None,
    verbose: int = 0,
    engine: str = DEFAULT_ENGINE,
    extra: dict[str, Any] | None = None,
) -> BaseAlgorithm:
    """A model of ``algo`` on ``env`` with ``params``, trained by ``engine`` (SB3 or SBX);
    unknown or unimplemented keys -> ConfigError. ``extra``: constructor arguments that are
    not hyperparameters (a demonstration run's replay buffer class)."""
    check_hyperparams(algo, params, engine)
    eng = get_engine(engine)
    # a deep copy: SB3 edits policy_kwargs in place (SAC adds use_sde), which would change
    # the caller's hyperparameters and the run spec they came from
    kwargs = copy.deepcopy({k: v for k, v in params.items() if k not in _OWN_KEYS})
    kwargs = eng.translate(algo, kwargs)
    policy = kwargs.pop("policy", "MlpPolicy")
    noise = params.get("action_noise")
    if noise is not None:
        n = env.action_space.shape[-1]
        std = float(params.get("action_noise_std", 0.1))
        kwargs["action_noise"] = ACTION_NOISE[noise](mean=np.zeros(n), sigma=std * np.ones(n))
    try:
        with warnings.catch_warnings():  # the demonstration buffer takes n_steps itself
            warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored because")
            model: BaseAlgorithm = model_class(algo, engine, params)(
                policy,
                env,
                seed=seed,
                tensorboard_log=tensorboard_log,
                verbose=verbose,
                device=torch_device(),
                **kwargs,
                **(extra or {}),
            )
    except TypeError as exc:
        raise ConfigError(f"bad hyperparameter for {algo}: {exc}") from None
    for key in (*BC_KEYS, "critic_subset"):  # attributes, saved with the model
        if key in params:
            setattr(model, key, params[key])
    return model
