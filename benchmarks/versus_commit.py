"""Steps/s of a training recipe at this checkout against an older commit built from git,
side by side in one run: each side trains ``--runs`` runs at once (a study's workers: each
pinned to its own core, one thread), in turn, ``--repeat`` times.

    .venv/bin/python benchmarks/versus_commit.py --base bba8988 --recipe fetch-demos \
        --classifier C.pt --demos D.h5
    .venv/bin/python benchmarks/versus_commit.py --base bba8988 --recipe fetch-oracle

The base commit's ``src/`` is exported with ``git archive`` and imported ahead of the
installed package (``PYTHONPATH``), with this checkout's environment: the benchmark times
the code, not the libraries. Each run is ``visreward train``'s whole command (set-up,
behaviour cloning, JAX's compile, the learning curve's episodes), and its figure is the
``steps_per_s`` its ``train.json`` records. Prints each run's figure, the median per side and
the ratio of this checkout to the base. Where the recipe's classifier is another
architecture at the base commit (one its code cannot load), ``--base-classifier`` gives that
side its own checkpoint, trained on the same demonstrations.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

RECIPES: dict[str, list[str]] = {
    "fetch-demos": ["--task", "fetch-reach-close", "--algo", "sac", "--engine", "sbx",
                    "--reward", "visual-sparse", "--demo-ratio", "0.5"],
    "fetch-oracle": ["--task", "fetch-reach", "--algo", "sac", "--engine", "sbx",
                     "--reward", "dense"],
    "pendulum-oracle": ["--task", "pendulum", "--algo", "sac", "--engine", "sbx",
                        "--reward", "dense"],
}
"""Name -> ``visreward train`` arguments (robot-fetch-close-v2's demonstration arm; the
tuned Fetch entry with the oracle's dense reward; a quick check of the benchmark itself)."""


def export_src(commit: str, into: Path) -> Path:
    """``commit``'s ``src/`` under ``into`` (``git archive``); the folder to import from."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "src"],
                          check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    return into / "src"


def train_pair(src: Path | None, args: list[str], out: Path, runs: int) -> list[float]:
    """``runs`` trainings at once, run ``i`` pinned to core ``i`` (of the cores this process
    may use); their steps/s. ``src`` None: this checkout."""
    cores = sorted(os.sched_getaffinity(0))
    env = {**os.environ, "OMP_NUM_THREADS": "1",
           "XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false"}
    if src is not None:
        env["PYTHONPATH"] = str(src)
    procs = []
    for i in range(runs):
        cmd = ["taskset", "-c", str(cores[i % len(cores)]), sys.executable, "-m",
               "visreward.cli", "train", *args, "--seed", str(i), "--threads", "1",
               "--quiet", "--out", str(out / f"run{i}")]
        procs.append(subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE, text=True))
    for p in procs:
        _, err = p.communicate()
        if p.returncode:
            raise SystemExit(f"a run failed ({p.returncode}):\n{err[-3000:]}")
    return [float(json.loads((out / f"run{i}" / "train.json").read_text())["steps_per_s"])
            for i in range(runs)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--base", default="bba8988", help="the commit to compare with")
    p.add_argument("--recipe", choices=sorted(RECIPES), default="fetch-demos")
    p.add_argument("--classifier", default=None, help="visual rewards' checkpoint")
    p.add_argument("--base-classifier", default=None,
                   help="the base side's checkpoint, where its recipe trains another "
                        "architecture (default: --classifier for both sides)")
    p.add_argument("--demos", default=None, help="demonstrations (HDF5) for the recipe")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--eval-every", type=int, default=1000)
    p.add_argument("--runs", type=int, default=2, help="runs at once per side")
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("set", nargs="*", metavar="key=value", help="hyperparameter overrides")
    a = p.parse_args(argv)
    args = [*RECIPES[a.recipe], "--steps", str(a.steps), "--eval-every", str(a.eval_every),
            "--eval-episodes", "10", *a.set]
    if "--demo-ratio" in args and not a.demos:
        p.error(f"recipe {a.recipe!r} needs --demos")
    if "visual-sparse" in args and not a.classifier:
        p.error(f"recipe {a.recipe!r} needs --classifier")
    args += ["--demos", a.demos] if a.demos else []
    clf = {a.base: a.base_classifier or a.classifier, "this checkout": a.classifier}
    sides: dict[str, list[float]] = {a.base: [], "this checkout": []}
    with tempfile.TemporaryDirectory() as tmp:
        base_src = export_src(a.base, Path(tmp) / "base")
        for r in range(a.repeat):
            for name, src in ((a.base, base_src), ("this checkout", None)):
                out = Path(tmp) / f"{name.replace(' ', '-')}-{r}"
                side_args = args + (["--classifier", clf[name]] if clf[name] else [])
                sides[name] += train_pair(src, side_args, out, a.runs)
                print(f"{name} round {r}: steps/s {sides[name][-a.runs:]}", flush=True)
    med = {k: statistics.median(v) for k, v in sides.items()}
    print(f"{a.recipe}: {a.runs} runs at once, {a.steps} steps each, {a.repeat} round(s)")
    if a.base_classifier:
        print(f"classifier: {a.base} {a.base_classifier}, this checkout {a.classifier}")
    print("| side | steps/s per run (each run) | median |")
    print("|---|---|---|")
    for k, v in sides.items():
        print(f"| {k} | {', '.join(f'{x:.1f}' for x in v)} | {med[k]:.1f} |")
    print(f"ratio (this checkout / {a.base}): {med['this checkout'] / med[a.base]:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
