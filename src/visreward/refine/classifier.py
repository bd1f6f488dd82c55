"""A success classifier whose success tail learns during RL (see :mod:`visreward.refine`).

:class:`OnlineClassifier` fits the :class:`~visreward.rewards.base.FrameClassifier`
protocol, so the visual reward wrappers use it like a fixed one. Each forward also keeps
the trunk's output of its frames (:attr:`last_embedding`, float16), which the refiner
stores per transition; :meth:`outputs_from_embedding` scores stored embeddings with the
current tail, and :meth:`fit_tail` trains the tail on embeddings.

``head`` says which head the run's reward reads, and so what a refinement trains:
``"success"`` trains the success tail on BCE; ``"progress"`` (a ``visual-progress`` run)
trains the progress tail on ``BCE + MSE(progress)``, the MSE's targets being the
demonstrations' own progress targets, 1 for a frame labelled a success and 0 for a
negative (a VICE negative is a frame the policy visited: no progress at all).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from visreward.classifiers.api import SuccessClassifier
from visreward.classifiers.engines import make_engine, torch_threads
from visreward.refine.modes import RefineSettings

REFINE_HEADS = ("success", "progress")
"""The heads a refinement can train (the head the run's reward reads)."""
EMBED_DTYPE = np.float16
"""Stored embeddings are float16: 1 KiB per frame for the 512-value trunk outputs."""
_CHUNK = 4096


def _draw(rng: np.random.Generator, main: np.ndarray, main_t: np.ndarray | None,
          extra: np.ndarray | None, extra_t: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` rows of one side of a refinement batch and their progress targets: half from
    ``extra`` (target ``extra_t``) where it is given and non-empty, the rest from ``main``
    (targets ``main_t``, or 0)."""
    if extra is not None and len(extra):
        k = n // 2 if len(main) else n
        idx = rng.integers(0, len(extra), k)
        xs: list[np.ndarray] = [extra[idx]]
        ts: list[np.ndarray] = [np.full(k, extra_t, np.float32)]
        if n - k:
            idx = rng.integers(0, len(main), n - k)
            xs.append(main[idx])
            ts.append(main_t[idx] if main_t is not None else np.zeros(n - k))
        return np.concatenate(xs), np.concatenate(ts).astype(np.float32)
    idx = rng.integers(0, len(main), n)
    t = main_t[idx] if main_t is not None else np.zeros(n)
    return main[idx], np.asarray(t, np.float32)


class OnlineClassifier:
    """Wraps a :class:`SuccessClassifier` (copied: the caller's stays as it is).

    Attributes:
        clf: the current version (its ``model`` is trained in place by :meth:`fit_tail`).
        last_embedding: the trunk outputs (N, C, h, w) float16 of the last
            :meth:`predict_heads` call.
        step: the environment step at which the current version was made (0: as loaded).
    """

    def __init__(self, clf: SuccessClassifier, settings: RefineSettings | None = None,
                 head: str = "success") -> None:
        if head not in REFINE_HEADS:
            raise ValueError(f"head must be one of {REFINE_HEADS}, got {head!r}")
        if head == "progress" and not clf.has_progress:
            raise ValueError(f"architecture {clf.arch!r} has no progress head to refine")
        self.clf = SuccessClassifier(copy.deepcopy(clf.model), copy.deepcopy(clf.metadata),
                                     engine=clf.engine_name, num_threads=clf.num_threads)
        self.settings = settings or RefineSettings()
        self.head = head
        self.step = 0
        self.last_embedding: np.ndarray | None = None
        self._engine: Any = None
        model = self.clf.model.eval()
        for p in model.parameters():
            p.requires_grad_(False)
        modules = model.progress_tail() if head == "progress" else model.success_tail()  # type: ignore[operator]
        self.tail = [p for m in modules for p in m.parameters()]
        for p in self.tail:
            p.requires_grad_(True)
        self.optimizer = torch.optim.Adam(self.tail, lr=self.settings.lr)

    # ---------------------------------------------------------------- FrameClassifier
    @property
    def metadata(self) -> dict[str, Any]:
        """The current version's metadata (the checkpoint's, as loaded)."""
        return dict(self.clf.metadata)

    @property
    def threshold(self) -> float:
        return self.clf.threshold

    @property
    def has_progress(self) -> bool:
        return self.clf.has_progress

    def _run(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        x = self.clf._check_frames(frames)
        if self._engine is None:
            self._engine = make_engine(self.clf.model, self.clf.engine_name,
                                       self.clf.num_threads, image_size=self.clf.image_size,
                                       embedding=True)
        prob, prog, emb = self._engine.run_all(x)
        assert emb is not None
        return prob, prog, emb.astype(EMBED_DTYPE)

    def predict_heads(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        prob, prog, self.last_embedding = self._run(frames)
        return prob, prog

    def predict(self, frames: np.ndarray) -> np.ndarray:
        return self.predict_heads(frames)[0]

    def predict_progress(self, frames: np.ndarray) -> np.ndarray:
        prog = self.predict_heads(frames)[1]
        if prog is None:
            raise ValueError(f"architecture {self.clf.arch!r} has no progress head")
        return prog

    def warm_up(self) -> OnlineClassifier:
        s = self.clf.image_size
        self._run(np.zeros((1, s, s, 3), dtype=np.uint8))
        return self

    # ---------------------------------------------------------------- embeddings
    def embed(self, frames: np.ndarray, chunk: int = 256) -> np.ndarray:
        """Trunk outputs of many frames (N, H, W, 3) uint8 -> (N, C, h, w) float16."""
        parts = [self._run(frames[i:i + chunk])[2] for i in range(0, len(frames), chunk)]
        return np.concatenate(parts) if parts else np.zeros((0,), EMBED_DTYPE)

    def outputs_from_embedding(self, emb: np.ndarray) -> dict[str, np.ndarray]:
        """Every head's output of stored embeddings (N, C, h, w) under the current tail:
        ``{"success": P (N,), "progress": (N,)}`` float32 (no ``"progress"`` without that
        head), as :func:`~visreward.rewards.head_outputs` gives for frames."""
        probs, progs = [], []
        model = self.clf.model
        with torch_threads(self.clf.num_threads), torch.inference_mode():
            for i in range(0, len(emb), _CHUNK):
                x = torch.from_numpy(np.asarray(emb[i:i + _CHUNK], dtype=np.float32))
                logit, prog = model.from_embedding(x)  # type: ignore[operator]
                probs.append(torch.sigmoid(logit).numpy())
                if prog is not None:
                    progs.append(prog.numpy())
        out = {"success": np.concatenate(probs).astype(np.float32) if probs
               else np.zeros(0, np.float32)}
        if self.has_progress:
            out["progress"] = (np.concatenate(progs).astype(np.float32) if progs
                               else np.zeros(0, np.float32))
        return out

    def heads_from_embedding(self, emb: np.ndarray) -> np.ndarray:
        """P(success) (N,) float32 of stored embeddings (N, C, h, w) under the current tail."""
        return self.outputs_from_embedding(emb)["success"]

    # ---------------------------------------------------------------- training
    def fit_tail(self, pos: np.ndarray, neg: np.ndarray, rng: np.random.Generator,
                 pos_extra: np.ndarray | None = None, neg_extra: np.ndarray | None = None,
                 pos_target: np.ndarray | None = None, neg_target: np.ndarray | None = None
                 ) -> float:
        """``settings.updates`` Adam steps on balanced batches: half drawn from ``pos``
        (label 1), half from ``neg`` (label 0); where ``pos_extra`` / ``neg_extra`` are
        given and non-empty, half of each side comes from them instead (e.g. labelled
        policy frames, or policy frames as VICE negatives). Mixup and label smoothing as
        in :class:`RefineSettings`.

        A progress refinement (``head="progress"``) adds the MSE of the progress head:
        ``pos_target`` / ``neg_target`` (one per row of ``pos`` / ``neg``, required) are
        the demonstrations' progress targets; an extra positive's target is 1, an extra
        negative's 0. Returns the mean loss; the inference engine is rebuilt on the next
        forward."""
        s = self.settings
        half = s.batch_size // 2
        model = self.clf.model
        progress = self.head == "progress"
        if progress and (pos_target is None or neg_target is None
                         or len(pos_target) != len(pos) or len(neg_target) != len(neg)):
            raise ValueError("a progress refinement needs one progress target per "
                             "demonstration frame (pos_target, neg_target)")
        losses = []
        with torch_threads(self.clf.num_threads):
            for _ in range(s.updates):
                xp, tp = _draw(rng, pos, pos_target, pos_extra, 1.0, half)
                xn, tn = _draw(rng, neg, neg_target, neg_extra, 0.0, half)
                x = np.concatenate([xp, xn])
                y = np.concatenate([np.ones(half), np.zeros(half)]).astype(np.float32)
                y = y * (1 - s.label_smoothing) + s.label_smoothing / 2
                xt = torch.from_numpy(x.astype(np.float32))
                yt = torch.from_numpy(y)
                tt = torch.from_numpy(np.concatenate([tp, tn]))
                if s.mixup > 0:
                    lam = torch.from_numpy(rng.beta(s.mixup, s.mixup, len(y)).astype(np.float32))
                    perm = torch.from_numpy(rng.permutation(len(y)))
                    xt = lam.view(-1, 1, 1, 1) * xt + (1 - lam.view(-1, 1, 1, 1)) * xt[perm]
                    yt = lam * yt + (1 - lam) * yt[perm]
                    tt = lam * tt + (1 - lam) * tt[perm]
                logit, prog = model.from_embedding(xt)  # type: ignore[operator]
                loss = F.binary_cross_entropy_with_logits(logit, yt)
                if progress:
                    loss = loss + F.mse_loss(prog, tt)
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                self.optimizer.step()
                losses.append(float(loss.item()))
        self._engine = None
        return float(np.mean(losses))

    def snapshot(self, step: int, extra: dict[str, Any] | None = None) -> SuccessClassifier:
        """The current version as a plain :class:`SuccessClassifier` (a copy), its metadata
        recording the step and how it was refined."""
        meta = copy.deepcopy(self.clf.metadata)
        meta["refined"] = {"step": int(step), **(extra or {})}
        return SuccessClassifier(copy.deepcopy(self.clf.model), meta,
                                 engine=self.clf.engine_name, num_threads=self.clf.num_threads)

    def load_tail(self, other: SuccessClassifier) -> None:
        """Take ``other``'s weights (a saved version of this classifier) and rebuild."""
        self.clf.model.load_state_dict(other.model.state_dict(), strict=True)
        self.clf.metadata = copy.deepcopy(other.metadata)
        self._engine = None
