"""Time left in a study, from the training speed that its own finished runs measured.

Runs of one grid differ in cost by two orders of magnitude (PPO trains at ~2000 steps/s,
SAC with a visual reward at ~50), so the time left is the sum of each remaining run's
expected cost, not the elapsed time per finished run. A run's cost is its steps over the
median steps/s of the finished runs most like it (same engine, task, algorithm and reward
kind; else the same engine, algorithm and kind on any task; then the same on any engine;
else any run), plus its test episodes
at their measured ms/step. Medians, because a run that shared the machine with other work
(or was paused) measures a speed far from the rest.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Iterable, Mapping
from typing import Any

from visreward.agents.spec import RunSpec
from visreward.rewards import get_reward
from visreward.tasks import get_task

Key = tuple[str, str, str, str]


def _keys(task: str, algo: str, reward: str, engine: str = "sb3") -> list[Key]:
    """Classes of like runs, most alike first: the same engine, task, algorithm and
    reward kind; the same engine on any task; then any engine."""
    kind = "visual" if get_reward(reward).visual else "oracle"
    return [(engine, task, algo, kind), (engine, "*", algo, kind), ("*", task, algo, kind),
            ("*", "*", algo, kind), ("*", "*", "*", "*")]


class CostModel:
    """Expected seconds of a run (training and its final test episodes)."""

    def __init__(self, eval_episodes: int, results: Iterable[Mapping[str, Any]] = ()) -> None:
        self.eval_episodes = eval_episodes
        self._speed: dict[Key, list[float]] = defaultdict(list)
        self._test_ms: dict[Key, list[float]] = defaultdict(list)
        for r in results:
            self.add(r)

    def add(self, result: Mapping[str, Any]) -> None:
        """Learn from one ``result.json`` (runs without a measured speed are skipped)."""
        spec, train = result.get("spec") or {}, result.get("train") or {}
        sps = train.get("steps_per_s")
        if not spec or not sps or sps <= 0:
            return
        test_ms = (result.get("eval") or {}).get("test_ms_per_step")
        for key in _keys(spec["task"], spec["algo"], spec["reward"], spec.get("engine", "sb3")):
            self._speed[key].append(float(sps))
            if test_ms is not None:
                self._test_ms[key].append(float(test_ms))

    def seconds(self, spec: RunSpec) -> float | None:
        """Expected seconds of ``spec``, or None before any run has finished."""
        for key in _keys(spec.task, spec.algo, spec.reward, spec.engine):
            if self._speed.get(key):
                test_ms = statistics.median(self._test_ms[key]) if self._test_ms[key] else 0.0
                test_s = self.eval_episodes * get_task(spec.task).episode_steps * test_ms / 1e3
                return spec.steps / statistics.median(self._speed[key]) + test_s
        return None


def time_left(
    model: CostModel,
    queued: Iterable[RunSpec],
    running: Iterable[tuple[RunSpec, float]] = (),
    workers: int = 1,
) -> float | None:
    """Seconds until ``queued`` and ``running`` (spec, seconds it has run) are done on
    ``workers`` workers, or None when the model cannot cost one of them yet."""
    total = 0.0
    for spec in queued:
        s = model.seconds(spec)
        if s is None:
            return None
        total += s
    for spec, elapsed in running:
        s = model.seconds(spec)
        if s is None:
            return None
        total += max(s - elapsed, 0.0)
    return total / max(workers, 1)
