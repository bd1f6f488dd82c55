"""What each part of the demonstration recipe costs in the gradient update: SBX SAC's
``train`` call on the same replay buffer, with and without the LayerNorm critic, the
demonstration rows of the batch and the BC term, and REDQ's critic ensemble
(``critic_subset``), timed side by side in one run.

    .venv/bin/python benchmarks/update_cost.py --task fetch-reach --repeat 5

Each variant is the task's packaged entry (Fetch: [256, 256] at batch 256 since session 24,
[400, 300] at 512 before; two gradient steps per call) plus one change at a time; its
buffer holds ``--fill`` random transitions and, for the demonstration variants, the same
number of random demonstration rows. The variants are timed in turn, ``--calls`` train
calls each after a warm-up call (JAX's compile), repeated ``--repeat`` times; prints the
median ms per train call and per environment step (the entry's ``train_freq``) and the
ratio to the first variant (``plain`` unless ``--only`` names another first).
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np

VARIANTS: dict[str, dict[str, Any]] = {
    "plain": {},
    "layer norm": {"layer_norm": True},
    "demo rows": {"demo_ratio": 0.5},
    "demo rows + BC term": {"demo_ratio": 0.5, "bc_weight": 5},
    "recipe (all three)": {"layer_norm": True, "demo_ratio": 0.5, "bc_weight": 5},
    "recipe, [256, 256]": {"layer_norm": True, "demo_ratio": 0.5, "bc_weight": 5,
                           "net_arch": [256, 256]},
    "recipe, [256, 256], batch 256": {"layer_norm": True, "demo_ratio": 0.5, "bc_weight": 5,
                                      "net_arch": [256, 256], "batch_size": 256},
    **{f"that + REDQ {n} critics (target: min of 2)": {"layer_norm": True, "demo_ratio": 0.5,
                                             "bc_weight": 5, "net_arch": [256, 256],
                                             "batch_size": 256, "n_critics": n,
                                             "critic_subset": 2} for n in (2, 4, 5, 10)},
}
"""Name -> the changes from the task's entry."""


def _model(task: str, change: dict[str, Any], fill: int, seed: int) -> Any:
    from visreward.agents import RunSpec
    from visreward.agents.algos import build_model, hyperparams
    from visreward.agents.demo_buffer import DemoTransitions, attach_demos, buffer_kwargs
    from visreward.agents.spec import env_factory

    params = hyperparams("sac", task)
    kwargs = dict(params.get("policy_kwargs") or {})
    if change.get("layer_norm"):
        kwargs["layer_norm"] = True
    if "net_arch" in change:
        kwargs["net_arch"] = change["net_arch"]
    if "n_critics" in change:
        kwargs["n_critics"] = change["n_critics"]
    params = {**params, "policy_kwargs": kwargs, "learning_starts": 0,
              **({"batch_size": change["batch_size"]} if "batch_size" in change else {}),
              **({"bc_weight": change["bc_weight"]} if "bc_weight" in change else {}),
              **({"critic_subset": change["critic_subset"]} if "critic_subset" in change
                 else {})}
    spec = RunSpec(task=task, algo="sac", reward="dense", seed=seed, steps=10, engine="sbx")
    env = env_factory(spec, render=False)()
    ratio = change.get("demo_ratio", 0.0)
    extra = buffer_kwargs(ratio) if ratio else None
    from stable_baselines3.common.vec_env import DummyVecEnv

    model = build_model("sac", DummyVecEnv([lambda: env]), params, seed, engine="sbx",
                        extra=extra)
    rng = np.random.default_rng(seed)
    rb = model.replay_buffer
    obs_dim = rb.observations.shape[-1]
    act_dim = rb.actions.shape[-1]
    for _ in range(fill):
        o, o2 = rng.normal(size=(1, obs_dim)), rng.normal(size=(1, obs_dim))
        a = rng.uniform(-1, 1, size=(1, act_dim))
        rb.add(o, o2, a, rng.normal(size=1), np.zeros(1), [{}])
    if ratio:
        demo = DemoTransitions(
            obs=rng.normal(size=(fill, obs_dim)).astype(np.float32),
            actions=rng.uniform(-1, 1, size=(fill, act_dim)).astype(np.float32),
            next_obs=rng.normal(size=(fill, obs_dim)).astype(np.float32),
            frames=np.zeros((fill, 1, 1, 3), np.uint8), measures=None, episodes=1,
            dropped_first=0)
        attach_demos(model, demo, rng.normal(size=fill).astype(np.float32))
    from stable_baselines3.common.utils import configure_logger

    model._logger = configure_logger(0, None, "", False)
    return model


def _variants(only: str) -> list[str]:
    """``--only``'s comma-separated names, where a name may hold commas itself
    ("recipe, [256, 256]"): at each place the longest variant's name that fits."""
    names, rest = [], only.strip()
    while rest:
        fits = [v for v in VARIANTS if rest == v or rest.startswith(v + ",")]
        if not fits:
            raise SystemExit(f"update_cost: no variant at {rest!r}; the variants: "
                             + "; ".join(VARIANTS))
        names.append(max(fits, key=len))
        rest = rest[len(names[-1]) + 1:].strip()
    return names


def time_calls(model: Any, calls: int) -> float:
    """Median seconds of one ``train`` call (the entry's gradient steps and batch size)."""
    steps, batch = int(model.gradient_steps), int(model.batch_size)
    model.train(gradient_steps=steps, batch_size=batch)  # compile
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        model.train(gradient_steps=steps, batch_size=batch)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="fetch-reach")
    p.add_argument("--fill", type=int, default=5000, help="transitions in each buffer")
    p.add_argument("--calls", type=int, default=50)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--only", default=None, help="comma-separated variants (default: all)")
    p.add_argument("--threads", type=int, default=1, help="XLA threads (a study worker's)")
    args = p.parse_args(argv)
    from visreward.agents.engines import set_xla_threads

    set_xla_threads(args.threads)  # before JAX's first import, as a run's worker does
    from visreward.agents.algos import hyperparams

    names = _variants(args.only) if args.only else list(VARIANTS)
    models = {n: _model(args.task, VARIANTS[n], args.fill, 0) for n in names}
    runs: dict[str, list[float]] = {n: [] for n in names}
    for _ in range(args.repeat):
        for n in names:  # in turn, so that a busy moment hits every variant
            runs[n].append(time_calls(models[n], args.calls))
    freq = int(hyperparams("sac", args.task).get("train_freq", 1))
    base = statistics.median(runs[names[0]])
    print(f"{args.task} SAC on SBX, median of {args.repeat} x {args.calls} train calls")
    print(f"| variant | ms per train call | ms per env step | x {names[0]} |")
    print("|---|---|---|---|")
    for n in names:
        ms = 1000 * statistics.median(runs[n])
        print(f"| {n} | {ms:.2f} | {ms / freq:.2f} | {ms / 1000 / base:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
