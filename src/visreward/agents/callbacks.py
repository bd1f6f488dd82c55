"""Training callbacks: oracle learning curve, reward health, resumable checkpoints, and how
far a run is (``progress.json``)."""

from __future__ import annotations

import csv
import itertools
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from visreward.agents.checkpoints import save_checkpoint
from visreward.agents.episodes import run_test_episode
from visreward.errors import VisrewardError
from visreward.io import atomic_path, read_json, write_json_atomic
from visreward.tasks import Task, episode_length, episode_success

PROGRESS_FILE = "progress.json"
"""A run folder's file of how far the run is (:class:`RunProgress`, :func:`read_progress`)."""
PROGRESS_KEYS = ("step", "steps", "steps_per_s", "left_s", "written")
"""What :meth:`RunProgress.write` writes there, and :func:`read_progress` needs."""
CURVE_FIELDS = (
    "step",
    "success_rate",
    "mean_length",
    "mean_oracle_dense_return",
    "mean_train_return",
    "wall_s",
    "mean_final_measure",
    "mean_train_length",
)
"""``mean_final_measure``: the oracle measure (|phi| or distance) at the episodes' last step,
the tie-break of ``visreward tune``. ``mean_train_return`` and ``mean_train_length``: the
return and the learner's steps of the last training episodes (SB3's episode buffer, up to
100); an episode started from a demonstration's step k has only 100 - k learner steps, so
compare runs with other starts by the return per step (their ratio). A curve written before
a column was added lacks it."""
HEALTH_FIELDS = (
    "step",
    "tp",
    "fp",
    "fn",
    "tn",
    "agreement",
    "mean_visual_reward",
    "mean_success_prob",
)
PROGRESS_HEALTH_FIELDS = ("mean_progress", "progress_rho")
"""Columns a run rewarded by the progress head adds: the head's mean on the interval's
visited states and its Spearman rank correlation with the oracle's -measure there (a
head that grades the approach ranks nearer states higher; an exploited head does not)."""


def run_oracle_episodes(
    model: Any, env: gym.Env, task: Task, seeds: list[int]
) -> tuple[list[bool], list[int], list[float], list[float]]:
    """Deterministic policy on seeded episodes: (successes, lengths, oracle dense returns,
    final oracle measures)."""
    succ, lens, rets, final = [], [], [], []
    for s in seeds:
        infos, _, _ = run_test_episode(model, env, s)
        m = np.asarray([i["oracle_measure"] for i in infos])
        succ.append(episode_success(m, task.threshold))
        lens.append(episode_length(m, task.threshold))
        rets.append(float(-m.sum()))
        final.append(float(m[-1]))
    return succ, lens, rets, final


SKILL_LEVEL = 0.8
"""The learning-curve success rate a run's time to skill is measured at."""


def _curve_points(curve: Path) -> list[tuple[int, float, float]]:
    """``(step, success rate, wall s)`` of each row of ``curve`` (none when it is missing)."""
    if not curve.exists():
        return []
    with curve.open(newline="") as f:
        return [(int(float(r["step"])), float(r["success_rate"]), float(r["wall_s"]))
                for r in csv.DictReader(f)]


def _skill(point: tuple[int, float, float], level: float) -> dict[str, Any]:
    return {"level": level, "step": point[0], "wall_s": point[2]}


def time_to_skill(curve: Path, level: float = SKILL_LEVEL) -> dict[str, Any] | None:
    """The environment step and wall time (s, training, cloning and curve evaluations,
    across resumes) of the first learning-curve point from which the curve holds: that
    point and the next are both at or above ``level`` success. One lucky point of 10
    episodes cannot set it, and a curve's last point, with no next one to confirm it, sets
    none. The step-0 point (after any cloning) counts. ``None`` when the curve never holds
    ``level``."""
    pts = _curve_points(curve)
    for here, after in itertools.pairwise(pts):
        if here[1] >= level and after[1] >= level:
            return _skill(here, level)
    return None


def first_point_at(curve: Path, level: float = SKILL_LEVEL) -> dict[str, Any] | None:
    """The first learning-curve point at or above ``level`` success, however lucky (the
    time to skill of train.json files written before :func:`time_to_skill` asked for a
    second point); ``None`` when there is none."""
    for p in _curve_points(curve):
        if p[1] >= level:
            return _skill(p, level)
    return None


def _append_csv(path: Path, fields: tuple[str, ...], row: dict[str, Any]) -> None:
    """Append ``row``; to a file begun by an older version (a resumed run), in that file's
    own columns, so that no row is written out of line with its header."""
    new = not path.exists()
    if not new:
        with path.open(newline="") as f:
            header = next(csv.reader(f), None)
        if header and tuple(header) != tuple(fields):
            fields = tuple(header)
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow(row)
        f.flush()
        os.fsync(f.fileno())


def truncate_csv(path: Path, max_step: int) -> None:
    """Drop rows past ``max_step`` (written after the checkpoint a resume starts from)."""
    if not path.exists():
        return
    with path.open() as f:
        rows = list(csv.DictReader(f))
        fields = rows[0].keys() if rows else None
    if fields is None:
        return
    kept = [r for r in rows if int(float(r["step"])) <= max_step]
    with atomic_path(path) as tmp, tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(fields))
        w.writeheader()
        w.writerows(kept)


class _Periodic(BaseCallback):
    """A callback that acts every ``every`` environment steps, counted across resumes."""

    def __init__(self, every: int) -> None:
        super().__init__()
        self.every = every
        self._next = every

    def _on_training_start(self) -> None:
        self._next = (self.model.num_timesteps // self.every + 1) * self.every

    def _due(self) -> bool:
        """True once per interval: when the step count passes the next multiple of ``every``."""
        if self.num_timesteps < self._next:
            return False
        self._next += self.every
        return True


CurveHook = Callable[[dict[str, Any]], bool]
"""Called with each learning-curve row; returning False stops the training there (how
``visreward tune`` prunes a poor trial)."""


class LearningCurve(_Periodic):
    """Every ``every`` steps, the oracle success rate of a short deterministic evaluation.

    With ``final_step`` (off-policy runs), the point due at that step is not recorded inside
    ``learn()``: an off-policy SB3 model trains once more after its last step's callbacks,
    and the final checkpoint, ``model.zip`` and the test episodes hold that model, so the
    caller records that point after ``learn()`` returns, with :meth:`point` (``held`` says it
    is due; :func:`visreward.agents.train.train_run`)."""

    def __init__(
        self,
        path: Path,
        env: gym.Env,
        task: Task,
        every: int,
        seeds: list[int],
        start_wall: float = 0.0,
        on_record: CurveHook | None = None,
        final_step: int | None = None,
    ) -> None:
        super().__init__(every)
        self.path, self.env, self.task, self.seeds = path, env, task, seeds
        self.start_wall = start_wall
        self.on_record = on_record
        self.final_step = final_step
        self.held = False  # the final step's point is due and waits for the final model
        self._t0 = time.perf_counter()
        self.last_step = -1
        self.stopped = False

    def _on_step(self) -> bool:
        if not self._due():
            return True
        if self.final_step is not None and self.num_timesteps >= self.final_step:
            self.held = True  # the caller records it after learn(), with :meth:`point`
            return True
        return self.point()

    def point(self) -> bool:
        """Record a point and hand it to ``on_record``: False when that stops the training."""
        row = self.record()
        if self.on_record is not None and not self.on_record(row):
            self.stopped = True
            return False
        return True

    def record(self) -> dict[str, Any]:
        succ, lens, rets, final = run_oracle_episodes(self.model, self.env, self.task,
                                                      self.seeds)
        buf: Any = self.model.ep_info_buffer or []
        train_ret = float(np.mean([e["r"] for e in buf])) if buf else float("nan")
        train_len = float(np.mean([e["l"] for e in buf])) if buf else float("nan")
        row = {
            "step": self.num_timesteps,
            "success_rate": float(np.mean(succ)),
            "mean_length": float(np.mean(lens)),
            "mean_oracle_dense_return": float(np.mean(rets)),
            "mean_train_return": train_ret,
            "wall_s": round(self.start_wall + time.perf_counter() - self._t0, 2),
            "mean_final_measure": float(np.mean(final)),
            "mean_train_length": train_len,
        }
        _append_csv(self.path, CURVE_FIELDS, row)
        self.last_step = self.num_timesteps
        if getattr(self.model, "_logger", None) is not None:  # none before learn() (step 0)
            self.logger.record("eval/oracle_success_rate", row["success_rate"])
            self.logger.record("eval/mean_length", row["mean_length"])
        return row


class RewardHealth(_Periodic):
    """Agreement of the visual reward's success decision with the oracle's on visited states.

    Every ``every`` steps, writes confusion counts (visual decision vs oracle success) of the
    interval to ``health.csv``. The visual decision is ``info["success_prob"] >= threshold``:
    pass the reward classifier's own ``threshold`` (stored in its checkpoint). ``extra()``
    gives the values of ``extra_fields`` (a refining run's own figures) for each row. With
    ``progress`` (a reward that reads the progress head), each row also has
    :data:`PROGRESS_HEALTH_FIELDS`: the success decision alone cannot see a progress head
    that rises far from the goal.
    """

    def __init__(self, path: Path, every: int, threshold: float = 0.5,
                 extra: Any = None, extra_fields: tuple[str, ...] = (),
                 progress: bool = False) -> None:
        super().__init__(every)
        self.path = path
        self.threshold = float(threshold)
        self.progress = progress
        self.extra = extra
        self.fields = (*HEALTH_FIELDS, *(PROGRESS_HEALTH_FIELDS if progress else ()),
                       *extra_fields)
        self._reset()

    def _reset(self) -> None:
        self.counts = np.zeros(4, dtype=np.int64)  # tp fp fn tn
        self.rewards: list[float] = []
        self.probs: list[float] = []
        self.progs: list[float] = []
        self.measures: list[float] = []

    def _on_step(self) -> bool:
        for info, r in zip(self.locals["infos"], self.locals["rewards"], strict=False):
            if "success_prob" not in info:
                continue
            v, o = info["success_prob"] >= self.threshold, bool(info["oracle_success"])
            self.counts[(0 if o else 1) if v else (2 if o else 3)] += 1
            self.rewards.append(float(r))
            self.probs.append(float(info["success_prob"]))
            if self.progress:
                self.progs.append(float(info["progress"]))
                self.measures.append(float(info["oracle_measure"]))
        if self._due():
            self.flush()
        return True

    def _on_training_end(self) -> None:
        self.flush()  # the steps since the last row (a run shorter than ``every`` has one)

    def flush(self) -> None:
        n = int(self.counts.sum())
        if n == 0:
            return
        tp, fp, fn, tn = (int(c) for c in self.counts)
        _append_csv(
            self.path,
            self.fields,
            {
                **(self.extra() if self.extra else {}),
                "step": self.num_timesteps,
                "tp": tp,
                "fp": fp,
                "fn": fn,
                "tn": tn,
                "agreement": (tp + tn) / n,
                "mean_visual_reward": float(np.mean(self.rewards)),
                "mean_success_prob": float(np.mean(self.probs)),
                **(self._progress_row() if self.progress else {}),
            },
        )
        self.logger.record("health/agreement", (tp + tn) / n)
        self._reset()

    def _progress_row(self) -> dict[str, float]:
        prog, measure = np.asarray(self.progs), np.asarray(self.measures)
        rho = float("nan")
        if len(prog) > 2 and np.ptp(prog) > 0 and np.ptp(measure) > 0:
            from scipy.stats import spearmanr

            rho = float(spearmanr(prog, -measure)[0])
        return {"mean_progress": float(prog.mean()), "progress_rho": round(rho, 4)}


class Checkpoint(_Periodic):
    """Every ``every`` steps, a checkpoint unit (:mod:`visreward.agents.checkpoints`);
    ``extra()`` gives what else its ``state.json`` records (e.g. the wall time so far)."""

    def __init__(self, folder: Path, every: int, extra: Any = None, write_files: Any = None
                 ) -> None:
        super().__init__(every)
        self.folder, self.extra, self.write_files = folder, extra, write_files

    def _on_step(self) -> bool:
        if self._due():
            self.save()
        return True

    def save(self) -> None:
        save_checkpoint(self.model, self.folder, self.extra() if self.extra else None,
                        self.write_files)


def format_left(seconds: float | None) -> str:
    """Time left as a reader wants it: ``?`` when unknown, minutes otherwise.

    >>> format_left(None), format_left(90), format_left(3 * 3600)
    ('?', '1.5 min', '180 min')
    """
    if seconds is None:
        return "?"
    return f"{seconds / 60:.0f} min" if seconds >= 600 else f"{seconds / 60:.1f} min"


def progress_line(row: dict[str, Any]) -> str:
    """One line from a ``progress.json`` row: the step, the share done, the speed and the
    time left at that speed."""
    share = 100 * row["step"] / max(row["steps"], 1)
    return (f"step {row['step']} of {row['steps']} ({share:.0f}%), {row['steps_per_s']:.1f} "
            f"steps/s, about {format_left(row['left_s'])} left")


class RunProgress(_Periodic):
    """Every ``every`` steps, ``progress.json``: the step, the run's steps, this training
    session's steps/s (from its first step or its resume, cloning not counted), the time
    left at that speed and when it was written; and a line on stdout (``[run HH:MM:SS]``)
    at most every ``log_every_s`` seconds, so a long run says in a study's log and in
    ``visreward study status`` how far it is before it ends. A run shorter than
    ``log_every_s`` prints nothing."""

    def __init__(self, path: Path, every: int, total: int, label: str,
                 log_every_s: float = 300.0) -> None:
        super().__init__(every)
        self.path, self.total, self.label, self.log_every_s = path, total, label, log_every_s
        self._t0 = self._last_line = 0.0
        self._step0 = 0

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self._t0 = self._last_line = time.perf_counter()
        self._step0 = self.model.num_timesteps

    def _on_step(self) -> bool:
        if self._due():
            self.write()
        return True

    def _on_training_end(self) -> None:
        self.write()

    def write(self) -> dict[str, Any]:
        now = time.perf_counter()
        sps = (self.num_timesteps - self._step0) / max(now - self._t0, 1e-9)
        left = (self.total - self.num_timesteps) / sps if sps > 0 else None
        row = {"step": self.num_timesteps, "steps": self.total, "steps_per_s": round(sps, 2),
               "left_s": None if left is None else round(max(left, 0.0), 1),
               "written": time.strftime("%Y-%m-%d %H:%M:%S")}
        write_json_atomic(self.path, row)
        if now - self._last_line >= self.log_every_s:
            self._last_line = now
            print(f"[run {time.strftime('%H:%M:%S')}] {self.label}: {progress_line(row)}",
                  flush=True)
        return row


def read_progress(folder: Path) -> dict[str, Any] | None:
    """A run folder's last ``progress.json`` (:class:`RunProgress`), or None when it has
    none yet or a damaged one."""
    path = folder / PROGRESS_FILE
    try:
        row = read_json(path) if path.exists() else None
    except VisrewardError:
        return None
    return row if isinstance(row, dict) and set(PROGRESS_KEYS) <= set(row) else None
