"""Where a training run's time goes: milliseconds per environment step in each part of it.

    .venv/bin/python benchmarks/profile_run.py --task fetch-reach-close --reward visual-sparse \
        --classifier C.pt --demos D.h5 --demo-ratio 0.5 --steps 3000 --engine sbx

Trains one real run (``visreward train``'s ``train_run``, the packaged recipe, a curve point
every ``--eval-every`` steps) while a thread samples the training thread's Python stack
every ``--interval`` ms and files each sample under the first part, in the order of
:data:`PARTS`, whose function is on the stack: JAX's compilations, the learning curve's
episodes, checkpoints, behaviour cloning, rendering, the classifier's forward, replay
sampling, the gradient update, the policy's action, the environment step (physics and
wrappers), the rest of SB3's loop (buffer add, callbacks, logging: "loop"). Time spent in C
(MuJoCo, XLA, onnxruntime) is filed under the Python frame that called it. Prints a table of
ms per environment step and the share of each part, and with ``--json PATH`` writes it.

Sampling is statistical: a part under about 1% is noise at the default 3000 steps.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path
from types import FrameType
from typing import Any

PARTS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("JIT compile", ("_cpp_pjit.<locals>.cache_miss", "trace_to_jaxpr")),
    ("curve episodes", ("LearningCurve.record",)),
    ("checkpoint", ("save_checkpoint",)),
    ("behaviour cloning", ("clone_actor",)),
    ("rendering", ("render_rgb",)),
    ("classifier forward", ("head_outputs",)),
    ("replay sampling", ("ReplayBuffer.sample", "DemoReplayBuffer.sample")),
    ("gradient update", ("SAC.train", "TD3.train", "DDPG.train", "_WithBC.train")),
    ("policy action", ("OffPolicyAlgorithm._sample_action", "OnPolicyAlgorithm.collect_rollouts")),
    ("environment step", ("DummyVecEnv.step_wait", "SubprocVecEnv.step_wait")),
    ("loop", ("collect_rollouts", "OffPolicyAlgorithm.learn", "OnPolicyAlgorithm.learn")),
    ("set-up", ("train_run",)),
)
"""(part, qualified names of functions whose presence on the stack files a sample there),
in priority order: a step of the curve's episodes counts as the curve, not as physics."""


def _names(frame: FrameType | None) -> set[str]:
    out = set()
    while frame is not None:
        code = frame.f_code
        out.add(getattr(code, "co_qualname", code.co_name))
        frame = frame.f_back
    return out


def classify(names: set[str]) -> str:
    """The part of :data:`PARTS` a stack (its functions' qualified names) belongs to."""
    for part, funcs in PARTS:
        if not names.isdisjoint(funcs):
            return part
    return "other"


class StackSampler:
    """Samples one thread's stack every ``interval`` seconds into :attr:`counts`."""

    def __init__(self, thread_id: int, interval: float) -> None:
        self.thread_id, self.interval = thread_id, interval
        self.counts: Counter[str] = Counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> StackSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        self._thread.join()

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            frame = sys._current_frames().get(self.thread_id)
            self.counts[classify(_names(frame))] += 1


def profile(spec: Any, out: Path, interval: float, demos: str | None) -> dict[str, Any]:
    """Train ``spec`` into ``out`` under a :class:`StackSampler`; ms per environment step
    per part (the wall time split in proportion to the samples)."""
    from visreward.agents.train import train_run

    t0 = time.perf_counter()
    with StackSampler(threading.get_ident(), interval) as sampler:
        result = train_run(spec, out, demos=demos, torch_threads=1)
    wall = time.perf_counter() - t0
    counts = sampler.counts
    n = max(sum(counts.values()), 1)
    setup_s = wall * (counts.pop("set-up", 0) + counts.pop("other", 0)) / n
    steps = max(int(result["steps"]), 1)
    parts = {part: round(1000 * wall * c / n / steps, 3) for part, c in counts.most_common()}
    return {"slug": spec.slug, "steps": steps, "wall_s": round(wall, 2),
            "set_up_s": round(setup_s, 2), "ms_per_step": round(sum(parts.values()), 3),
            "samples": n, "parts": parts, "steps_per_s": result["steps_per_s"]}


def table(res: dict[str, Any]) -> str:
    lines = [f"{res['slug']}: {res['steps']} steps in {res['wall_s']} s, of which set-up "
             f"(imports, demonstrations, the classifier's engine, the first compile) "
             f"{res['set_up_s']} s; {res['ms_per_step']} ms per step after it "
             f"({res['samples']} samples)",
             "| part | ms per env step | share |", "|---|---|---|"]
    for part, ms in res["parts"].items():
        lines.append(f"| {part} | {ms:.2f} | {100 * ms / res['ms_per_step']:.1f}% |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="fetch-reach-close")
    p.add_argument("--algo", default="sac")
    p.add_argument("--engine", default="sbx")
    p.add_argument("--reward", default="visual-sparse")
    p.add_argument("--classifier", default=None)
    p.add_argument("--demos", default=None)
    p.add_argument("--demo-ratio", type=float, default=0.0)
    p.add_argument("--demo-kinds", default=None)
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--eval-every", type=int, default=1000)
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--interval", type=float, default=5.0, help="sampling period (ms)")
    p.add_argument("--json", default=None, help="also write the figures to this file")
    p.add_argument("set", nargs="*", metavar="key=value", help="hyperparameter overrides")
    args = p.parse_args(argv)
    from visreward.agents import RunSpec, parse_overrides

    spec = RunSpec(task=args.task, algo=args.algo, reward=args.reward, seed=0,
                   steps=args.steps, classifier=args.classifier, engine=args.engine,
                   overrides=parse_overrides(args.set), eval_every=args.eval_every,
                   eval_episodes=args.eval_episodes, checkpoint_every=args.steps,
                   demo_ratio=args.demo_ratio,
                   demo_kinds=args.demo_kinds.split(",") if args.demo_kinds else None,
                   demos=args.demos if args.demo_ratio else None)
    with tempfile.TemporaryDirectory() as tmp:
        res = profile(spec, Path(tmp) / "run", args.interval / 1000, None)
    print(table(res))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
