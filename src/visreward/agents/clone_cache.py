"""A cloned actor computed once and shared by the runs that would clone it identically.

The runs of a study that differ only in their reward or control arm (visual dense,
``constant``, ``bc-only`` of one seed) clone the same actor: the same initial actor (the
seed), the same demonstration states and actions, the same steps, batch and noise key.
:func:`cached_clone` computes :func:`~visreward.agents.bc.clone_actor` once per
:func:`clone_key` and stores the cloned actor state and the model's key after it in
``cache/KEY.msgpack`` (and its losses and wall time in ``KEY.json``, written last); a run
with the same key loads them instead, bit for bit what its own cloning would compute
(tests/agents/test_clone_cache.py). The key hashes everything the cloning reads, including
the code's commit and the JAX, Flax and SBX versions, so a changed recipe or code misses.

A run that loads a clone records ``from_cache`` (the key) and ``load_s`` in its
``bc_pretrain.json``, and counts the clone's own recorded ``wall_s`` in its wall time and
time to skill, as if it had cloned: the figures stay those of the recipe.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

import flax.serialization
import numpy as np

from visreward.agents.bc import clone_actor
from visreward.io import atomic_path, read_json, write_json_atomic
from visreward.provenance import git_commit, package_version

_PACKAGES = ("jax", "flax", "sbx-rl")


def _name(obj: Any) -> str:
    """A callable's or object's stable name for the key (its repr may hold an address)."""
    return str(getattr(obj, "__qualname__", None) or getattr(obj, "__name__", None)
               or type(obj).__name__)


def clone_key(model: Any, steps: int, seed: int) -> str:
    """The SHA-256 of what :func:`~visreward.agents.bc.clone_actor` reads: the initial actor
    state (parameters, optimiser state), the model's key, the demonstration states and
    actions, ``steps``, ``seed``, the batch size, learning rate and policy keywords, the
    code's commit and the JAX, Flax and SBX versions."""
    rb = model.replay_buffer
    h = hashlib.sha256()
    h.update(flax.serialization.to_bytes(model.policy.actor_state))
    h.update(np.asarray(model.key).tobytes())
    for arr in (rb.demo_obs, rb.demo_actions):
        arr = np.ascontiguousarray(arr)
        h.update(f"{arr.dtype}{arr.shape}".encode())
        h.update(arr.tobytes())
    versions = {name: package_version(name) for name in _PACKAGES}
    settings = {"steps": int(steps), "seed": int(seed), "batch_size": int(model.batch_size),
                "learning_rate": float(model.lr_schedule(1.0)),
                "policy_kwargs": model.policy_kwargs, "commit": git_commit(), **versions}
    h.update(json.dumps(settings, sort_keys=True, default=_name).encode())
    return h.hexdigest()


def cached_clone(model: Any, steps: int, seed: int, cache: Path | None) -> dict[str, Any]:
    """Clone ``model``'s actor as :func:`~visreward.agents.bc.clone_actor` does, through
    ``cache`` (None: no cache). Returns the cloning's losses and ``wall_s`` (the clone's own
    time, whether computed now or loaded), plus ``from_cache`` and ``load_s`` when loaded."""
    if cache is None:
        return _timed_clone(model, steps, seed)
    key = clone_key(model, steps, seed)
    state_file, stats_file = cache / f"{key}.msgpack", cache / f"{key}.json"
    if stats_file.exists() and state_file.exists():
        t0 = time.perf_counter()
        target = {"actor_state": model.policy.actor_state, "key": model.key}
        loaded = flax.serialization.from_bytes(target, state_file.read_bytes())
        model.policy.actor_state, model.key = loaded["actor_state"], loaded["key"]
        return {**read_json(stats_file), "from_cache": key,
                "load_s": round(time.perf_counter() - t0, 3)}
    stats = _timed_clone(model, steps, seed)
    cache.mkdir(parents=True, exist_ok=True)
    with atomic_path(state_file) as tmp:
        tmp.write_bytes(flax.serialization.to_bytes(
            {"actor_state": model.policy.actor_state, "key": model.key}))
    write_json_atomic(stats_file, stats)  # last: its presence says the entry is whole
    return stats


def _timed_clone(model: Any, steps: int, seed: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    stats = clone_actor(model, steps, seed)
    return {**stats, "wall_s": round(time.perf_counter() - t0, 2)}
