"""The refinement callback: stores what the policy saw, refines, relabels the replay buffer.

:class:`RefinementCallback` is an SB3 callback (it works the same under SBX, whose off-policy
algorithms use SB3's replay buffers and rollout loop). Per vector step it keeps the trunk
embedding of every env's frame:

* off-policy runs: at the replay-buffer slot the transition is about to be written to (SB3
  calls the callback just before it stores the transition), so that after each round
  every stored reward is recomputed from its own frame's embedding with the new tail;
* every run: in a ring of the last ``window`` steps, where ``vice`` draws its negatives.

``query`` mode also keeps, per env, the frame of the current episode with the highest
output of the head the reward reads (P, or the progress head for ``visual-progress``); at a
round the episodes' best frames, highest first, go to the labeller.

PPO refines only between rollouts (at a rollout's end, after its advantages were computed
with the old classifier); no reward of the old classifier outlives one rollout, so there
is nothing to relabel.

Each round saves the new classifier version as ``classifiers/step-<N>.pt`` in the run
folder and updates :attr:`RefinementCallback.stats` (rounds, labels used, loss, P on the
demonstrations' success frames), which ``health.csv`` records.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from visreward.io import atomic_path, ensure_dir
from visreward.refine.classifier import EMBED_DTYPE, OnlineClassifier
from visreward.refine.labellers import Labeller
from visreward.rewards.base import RewardSpec

REFINE_FIELDS = ("clf_step", "refine_rounds", "labels_used", "refine_loss", "demo_success_p")
"""Columns a refining run adds to ``health.csv``."""
STATE_FILE = "refine_state.npz"
CLASSIFIER_FILE = "classifier.pt"
COLLAPSE_P = 0.5
"""A round that leaves mean P on the demonstrations' success frames below this is reported."""


@dataclass
class DemoEmbeddings:
    """The demonstrations' frames as trunk embeddings, split by label, with their progress
    targets (``None`` unless the refinement trains the progress head)."""

    pos: np.ndarray
    neg: np.ndarray
    pos_target: np.ndarray | None = None
    neg_target: np.ndarray | None = None

    @classmethod
    def of(cls, clf: OnlineClassifier, frames: np.ndarray, success: np.ndarray,
           progress: np.ndarray | None = None) -> DemoEmbeddings:
        """``progress``: each frame's progress target (what the classifier's progress head
        was trained to regress), for a progress refinement."""
        emb = clf.embed(frames)
        if progress is None:
            return cls(emb[success], emb[~success])
        t = np.asarray(progress, np.float32)
        return cls(emb[success], emb[~success], t[success], t[~success])


class _Growable:
    """An array of embedding rows (slot, n_envs, C, h, w) that grows to its slots in use."""

    def __init__(self, n_envs: int, shape: tuple[int, ...], capacity: int) -> None:
        self.shape, self.n_envs, self.limit = shape, n_envs, capacity
        self.data = np.zeros((min(capacity, 1024), n_envs, *shape), EMBED_DTYPE)
        self.filled = 0  # slots written at least once (from 0 up)

    def put(self, slot: int, rows: np.ndarray) -> None:
        if slot >= len(self.data):
            new = min(self.limit, max(slot + 1, 2 * len(self.data)))
            grown = np.zeros((new, self.n_envs, *self.shape), EMBED_DTYPE)
            grown[: len(self.data)] = self.data
            self.data = grown
        self.data[slot] = rows
        self.filled = max(self.filled, slot + 1)


class RefinementCallback(BaseCallback):
    """Refines a :class:`OnlineClassifier` during RL (see the module docstring).

    Args:
        clf: the live classifier (the one the visual reward wrapper scores with).
        mode: ``"vice"`` or ``"query"``.
        every: environment steps between rounds.
        demos: the training demonstrations' embeddings.
        reward: the run's visual reward (for relabelling).
        out: the run folder (versions go to ``out / "classifiers"``).
        labeller: answers ``query`` rounds.
        queries: the label budget of the run (``query``).
        rounds_planned: how many rounds the run will have (spreads the budget).
        seed: seeds the rounds' sampling.
        log: prints a line per round.
        reward_scale: the run's ``reward_scale`` (recomputed rewards are scaled as the
            env's are).
    """

    def __init__(self, clf: OnlineClassifier, mode: str, every: int,
                 demos: DemoEmbeddings, reward: RewardSpec, out: Path, *,
                 labeller: Labeller | None = None, queries: int = 0,
                 rounds_planned: int = 1, seed: int = 0,
                 log: Callable[[str], None] = print, reward_scale: float = 1.0) -> None:
        super().__init__()
        if mode not in ("vice", "query"):
            raise ValueError(f"RefinementCallback mode must be 'vice' or 'query', got {mode!r}")
        if mode == "query" and labeller is None:
            raise ValueError("query refinement needs a labeller")
        self.clf, self.mode, self.every, self.demos = clf, mode, every, demos
        self.reward, self.out, self.labeller, self.queries = reward, out, labeller, queries
        self.per_round = max(1, math.ceil(queries / max(1, rounds_planned))) if queries else 0
        self.seed, self.log, self.reward_scale = seed, log, float(reward_scale)
        self.shape = tuple(demos.pos.shape[1:] if len(demos.pos) else demos.neg.shape[1:])
        self.window = clf.settings.window
        self.store: _Growable | None = None  # replay-buffer aligned (off-policy)
        self.recent: np.ndarray | None = None  # ring (window, C, h, w)
        self.recent_n = 0  # rows written into the ring (all time)
        self.lab_emb = np.zeros((0, *self.shape), EMBED_DTYPE)
        self.lab_y = np.zeros(0, dtype=bool)
        self._best: list[tuple[float, np.ndarray | None, dict[str, Any] | None, np.ndarray | None]]
        self._best = []
        self._cands: list[tuple[float, np.ndarray, dict[str, Any], np.ndarray]] = []
        self.next_round = every
        self.stats: dict[str, Any] = {"clf_step": 0, "refine_rounds": 0, "labels_used": 0,
                                      "refine_loss": float("nan"),
                                      "demo_success_p": self._demo_p(), "refine_s": 0.0,
                                      "relabel_s": 0.0, "collapsed_at": []}
        self.history: list[dict[str, Any]] = []
        self.after_round: Callable[[], None] | None = None
        """Called after each round's relabelling (a demonstration run rescores its
        demonstration transitions with the refined classifier)."""

    # ------------------------------------------------------------------ set-up
    def _on_training_start(self) -> None:
        n_envs = self.training_env.num_envs
        if self.recent is None:
            self.recent = np.zeros((self.window, *self.shape), EMBED_DTYPE)
        if isinstance(self.model, OffPolicyAlgorithm):
            rb = self.model.replay_buffer
            assert rb is not None
            if self.store is None:
                self.store = _Growable(n_envs, self.shape, rb.buffer_size)
            self.store.limit = rb.buffer_size
        if not self._best:
            self._best = [(-np.inf, None, None, None)] * n_envs
        self.next_round = (self.num_timesteps // self.every + 1) * self.every

    # ------------------------------------------------------------------ per step
    def _on_step(self) -> bool:
        emb = self.clf.last_embedding
        if emb is None:
            raise RuntimeError("RefinementCallback needs the run's VecVisualReward to score "
                               "with its OnlineClassifier")
        if self.store is not None:
            rb = self.model.replay_buffer  # type: ignore[attr-defined]
            self.store.put(int(rb.pos), emb)
        assert self.recent is not None
        for row in emb:
            self.recent[self.recent_n % self.window] = row
            self.recent_n += 1
        if self.mode == "query":
            self._track_best(emb)
        if self.store is not None and self.num_timesteps >= self.next_round:
            self.refine_round()
            # this step's transition is stored after the callback: give it the new reward
            rewards = self.locals.get("rewards")
            if isinstance(rewards, np.ndarray):
                rewards[:] = self._rewards(emb)
        return True

    def _on_rollout_end(self) -> None:
        if self.store is None and self.num_timesteps >= self.next_round:
            self.refine_round()  # on-policy: between rollouts

    def _track_best(self, emb: np.ndarray) -> None:
        from visreward.rewards.wrappers import FRAME_KEY

        infos, dones = self.locals["infos"], self.locals["dones"]
        key = self.reward.head_info_key  # the head the reward reads: its best frames
        for i, info in enumerate(infos):
            p = float(info.get(key, -np.inf))
            if p > self._best[i][0] and FRAME_KEY in info:
                keep = {k: v for k, v in info.items() if k != FRAME_KEY
                        and isinstance(v, (bool, int, float, np.bool_, np.number))}
                self._best[i] = (p, info[FRAME_KEY], keep, emb[i].copy())
            if dones[i]:
                self._push_best(i)

    def _push_best(self, i: int) -> None:
        p, frame, info, emb = self._best[i]
        if frame is not None and info is not None and emb is not None:
            self._cands.append((p, frame, info, emb))
        self._best[i] = (-np.inf, None, None, None)

    # ------------------------------------------------------------------ a round
    def _demo_p(self) -> float:
        if not len(self.demos.pos):
            return float("nan")
        return float(self.clf.heads_from_embedding(self.demos.pos).mean())

    def _rewards(self, emb: np.ndarray) -> np.ndarray:
        heads = self.clf.outputs_from_embedding(emb)
        return self.reward.reward_of(heads, self.clf.threshold) * self.reward_scale

    def _recent(self) -> np.ndarray:
        assert self.recent is not None
        return self.recent[: min(self.recent_n, self.window)]

    def refine_round(self) -> None:
        """One round now: train, save the version, relabel the replay buffer."""
        t0 = time.perf_counter()
        step = int(self.num_timesteps)
        rng = np.random.default_rng([self.seed, step])
        asked = 0
        targets = {"pos_target": self.demos.pos_target, "neg_target": self.demos.neg_target}
        if self.mode == "vice":
            loss = self.clf.fit_tail(self.demos.pos, self.demos.neg, rng,
                                     neg_extra=self._recent(), **targets)
        else:
            asked = self._ask(rng)
            pos_x = self.lab_emb[self.lab_y]
            neg_x = self.lab_emb[~self.lab_y]
            loss = self.clf.fit_tail(self.demos.pos, self.demos.neg, rng,
                                     pos_extra=pos_x, neg_extra=neg_x, **targets)
        self.clf.step = step
        demo_p = self._demo_p()
        refine_s = time.perf_counter() - t0
        t1 = time.perf_counter()
        if self.store is not None:
            self.relabel()
        if self.after_round is not None:
            self.after_round()
        relabel_s = time.perf_counter() - t1
        self.stats.update(clf_step=step, refine_loss=round(loss, 5),
                          demo_success_p=round(demo_p, 4),
                          refine_s=round(self.stats["refine_s"] + refine_s, 3),
                          relabel_s=round(self.stats["relabel_s"] + relabel_s, 3))
        self.stats["refine_rounds"] += 1
        if demo_p < COLLAPSE_P:
            self.stats["collapsed_at"].append(step)
            self.log(f"refinement at step {step}: mean P on the demonstrations' success "
                     f"frames fell to {demo_p:.3f} (< {COLLAPSE_P})")
        self.save_version(step)
        self.history.append({"step": step, "loss": loss, "demo_success_p": demo_p,
                             "asked": asked, "labels_used": self.stats["labels_used"],
                             "refine_s": refine_s, "relabel_s": relabel_s})
        self.next_round = (step // self.every + 1) * self.every
        if self.logger is not None:
            self.logger.record("refine/loss", loss)
            self.logger.record("refine/demo_success_p", demo_p)
            self.logger.record("refine/labels_used", self.stats["labels_used"])

    def _ask(self, rng: np.random.Generator) -> int:
        """Label the best frames of this interval's episodes; returns how many were asked."""
        for i in range(len(self._best)):
            self._push_best(i)  # episodes still running count with their best so far
        room = min(self.per_round, self.queries - self.stats["labels_used"])
        cands, self._cands = sorted(self._cands, key=lambda c: -c[0]), []
        if room <= 0 or not cands:
            return 0
        chosen = cands[:room]
        frames = np.stack([c[1] for c in chosen])
        infos = [c[2] for c in chosen]
        assert self.labeller is not None
        labels = np.asarray(self.labeller.label(frames, infos), dtype=bool)
        if labels.shape != (len(chosen),):
            raise ValueError(f"the labeller returned {labels.shape} labels for "
                             f"{len(chosen)} frames")
        self.lab_emb = np.concatenate([self.lab_emb, np.stack([c[3] for c in chosen])])
        self.lab_y = np.concatenate([self.lab_y, labels])
        self.stats["labels_used"] += len(chosen)
        folder = ensure_dir(self.out / "queries", "queries folder")
        target = folder / f"step-{int(self.num_timesteps):09d}.npz"
        with atomic_path(target) as tmp, tmp.open("wb") as f:
            np.savez_compressed(f, frames=frames, labels=labels,
                                p=np.asarray([c[0] for c in chosen], np.float32))
        return len(chosen)

    def relabel(self) -> None:
        """Every stored transition's reward from its frame's embedding, current tail."""
        assert self.store is not None
        rb = self.model.replay_buffer  # type: ignore[attr-defined]
        n = int(rb.buffer_size if rb.full else rb.pos)
        n = min(n, self.store.filled)
        if n == 0:
            return
        emb = self.store.data[:n]
        r = self._rewards(emb.reshape(-1, *self.shape)).reshape(n, -1)
        rb.rewards[:n] = r.astype(rb.rewards.dtype)

    def save_version(self, step: int) -> Path:
        folder = ensure_dir(self.out / "classifiers", "classifier versions folder")
        path = folder / f"step-{step:09d}.pt"
        self.clf.snapshot(step, {"mode": self.mode,
                                 "labels_used": self.stats["labels_used"]}).save(path)
        return path

    # ------------------------------------------------------------------ checkpoints
    def write_state(self, folder: Path) -> None:
        """This refiner's state into a checkpoint unit being written (``folder``)."""
        self.clf.snapshot(self.clf.step, {"mode": self.mode}).save(folder / CLASSIFIER_FILE)
        store = self.store.data[: self.store.filled] if self.store is not None else None
        with (folder / STATE_FILE).open("wb") as f:
            np.savez(f, store=store if store is not None else np.zeros(0, EMBED_DTYPE),
                     has_store=np.asarray(store is not None),
                     recent=self._recent(), recent_n=np.asarray(self.recent_n),
                     lab_emb=self.lab_emb, lab_y=self.lab_y,
                     stats=np.asarray(json.dumps(self.stats)),
                     history=np.asarray(json.dumps(self.history)))

    def read_state(self, folder: Path) -> None:
        """Restore what :meth:`write_state` wrote (call before training resumes)."""
        from visreward.classifiers import SuccessClassifier

        version = SuccessClassifier.load(folder / CLASSIFIER_FILE)
        self.clf.load_tail(version)
        self.clf.step = int(version.metadata.get("refined", {}).get("step", 0))
        with np.load(folder / STATE_FILE, allow_pickle=False) as z:
            if bool(z["has_store"]):
                store = z["store"]
                n_envs = store.shape[1] if store.ndim > 1 else 1
                self.store = _Growable(n_envs, self.shape, max(len(store), 1))
                if len(store):
                    self.store.data = store.copy()
                    self.store.filled = len(store)
            recent = z["recent"]  # the ring as it was (a prefix until it filled)
            self.recent = np.zeros((self.window, *self.shape), EMBED_DTYPE)
            self.recent[: len(recent)] = recent
            self.recent_n = int(z["recent_n"])
            self.lab_emb, self.lab_y = z["lab_emb"], z["lab_y"].astype(bool)
            self.stats = json.loads(str(z["stats"]))
            self.history = json.loads(str(z["history"]))
