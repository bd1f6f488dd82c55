"""SBX (JAX) against SB3 (PyTorch): training steps/s side by side in one invocation, and
success at an equal budget.

    .venv/bin/python benchmarks/engines.py [--task pendulum --task reacher] [--algo sac ...]
        [--steps 3000] [--repeat 1] [--success-steps 15000] [--no-success]

For each task, algorithm and reward (``dense``, ``visual-dense``), the same run spec is
trained by both engines, alternating (``--repeat N``: N pairs, medians and the median of
the N pair ratios, as ``throughput.py``). Each engine's figure is steps/s of
``model.learn`` (set-up excluded) and, for SBX, the same with JAX's compile time (measured
by JAX's own monitoring events) taken out: SBX compiles its update once per run, which a
short benchmark run pays in full and a study run amortises. ``learning_starts`` is 100 so
every run updates from early on. Without ``--no-success`` it then trains Pendulum SAC for
``--success-steps`` with the packaged hyperparameters on both engines and prints success
over 100 test episodes.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

COMPILE_S: list[float] = []


def _listen_for_compiles() -> None:
    import jax

    def on(event: str, duration: float, **_: Any) -> None:
        if event.endswith("backend_compile_duration") or "compile_time" in event:
            COMPILE_S.append(duration)

    jax.monitoring.register_event_duration_secs_listener(on)


def _classifier(task: str, folder: Path) -> str:
    from visreward.classifiers import train_classifier
    from visreward.demos.collect import collect
    from visreward.tasks import get_task

    ds = collect(get_task(task), 4, seed=0, progress=False)
    clf, _ = train_classifier(ds, "tcnn", seed=0, epochs=1, progress_bar=False)
    path = folder / f"{task}-tcnn.pt"
    clf.save(path)
    return str(path)


def _train(spec: Any, out: Path) -> dict[str, float]:
    from visreward.agents.train import train_run

    before = sum(COMPILE_S)
    res = train_run(spec, out, torch_threads=1)
    compile_s = sum(COMPILE_S) - before
    steps = float(res["steps"])
    wall = float(res["wall_s"])
    return {"sps": steps / wall, "sps_no_compile": steps / max(wall - compile_s, 1e-9),
            "compile_s": compile_s}


def throughput(args: argparse.Namespace, folder: Path) -> list[dict[str, Any]]:
    from visreward.agents import RunSpec

    rows = []
    for task in args.task:
        clf = _classifier(task, folder)
        for algo in args.algo:
            for reward in ("dense", "visual-dense"):
                got: dict[str, list[dict[str, float]]] = {"sb3": [], "sbx": []}
                for rep in range(args.repeat):
                    for engine in ("sb3", "sbx"):
                        spec = RunSpec(
                            task=task, algo=algo, reward=reward, seed=0, steps=args.steps,
                            classifier=clf if reward != "dense" else None,
                            overrides={"learning_starts": 100} if algo != "ppo" else {},
                            eval_every=10 * args.steps, eval_episodes=1,
                            checkpoint_every=10 * args.steps, engine=engine)
                        got[engine].append(_train(spec, folder / f"{task}-{algo}-{reward}-"
                                                                  f"{engine}-{rep}"))
                ratios = [x["sps"] / s["sps"] for s, x in zip(got["sb3"], got["sbx"], strict=True)]
                steady = [x["sps_no_compile"] / s["sps"]
                          for s, x in zip(got["sb3"], got["sbx"], strict=True)]
                row = {
                    "task": task, "algo": algo, "reward": reward,
                    "sb3_sps": round(float(np.median([r["sps"] for r in got["sb3"]])), 1),
                    "sbx_sps": round(float(np.median([r["sps"] for r in got["sbx"]])), 1),
                    "ratio": round(float(np.median(ratios)), 2),
                    "ratio_no_compile": round(float(np.median(steady)), 2),
                    "sbx_compile_s": round(float(np.median([r["compile_s"]
                                                            for r in got["sbx"]])), 1),
                }
                rows.append(row)
                print(json.dumps(row), flush=True)
    return rows


def success(args: argparse.Namespace, folder: Path) -> list[dict[str, Any]]:
    from visreward.agents import RunSpec
    from visreward.agents.evaluate import evaluate_run

    rows = []
    for engine in ("sb3", "sbx"):
        spec = RunSpec(task="pendulum", algo="sac", reward="dense", seed=0,
                       steps=args.success_steps, eval_every=args.success_steps,
                       eval_episodes=1, checkpoint_every=args.success_steps, engine=engine)
        out = folder / f"success-{engine}"
        t = _train(spec, out)
        ev = evaluate_run(out, episodes=100, progress=False)
        row = {"engine": engine, "steps": args.success_steps,
               "success_rate": ev["success_rate"], "sps": round(t["sps"], 1),
               "compile_s": round(t["compile_s"], 1)}
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", action="append", default=None)
    p.add_argument("--algo", action="append", default=None)
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--success-steps", type=int, default=15000)
    p.add_argument("--no-success", action="store_true")
    p.add_argument("--no-throughput", action="store_true")
    args = p.parse_args()
    args.task = args.task or ["pendulum", "reacher"]
    args.algo = args.algo or ["ddpg", "td3", "sac", "ppo"]
    from visreward.agents.engines import set_xla_threads

    set_xla_threads(1)  # as `visreward train` (1 thread) and a 2-worker study on 2 cores
    import torch

    torch.set_num_threads(1)
    _listen_for_compiles()
    with tempfile.TemporaryDirectory() as tmp:
        rows = [] if args.no_throughput else throughput(args, Path(tmp))
        succ = [] if args.no_success else success(args, Path(tmp))
    if rows:
        print(f"\n{'task':12s} {'algo':5s} {'reward':13s} {'SB3 st/s':>9s} {'SBX st/s':>9s} "
              f"{'SBX/SB3':>8s} {'w/o compile':>11s} {'compile s':>9s}")
        for r in rows:
            print(f"{r['task']:12s} {r['algo']:5s} {r['reward']:13s} {r['sb3_sps']:9.1f} "
                  f"{r['sbx_sps']:9.1f} {r['ratio']:8.2f} {r['ratio_no_compile']:11.2f} "
                  f"{r['sbx_compile_s']:9.1f}")
    if succ:
        print("\nPendulum SAC, dense, equal budget, 100 test episodes:")
        for r in succ:
            print(f"  {r['engine']}: {r['steps']} steps, success {r['success_rate']:.0%}, "
                  f"{r['sps']} steps/s, compile {r['compile_s']} s")


if __name__ == "__main__":
    main()
