"""Classifier inference speed: ms/frame per architecture, engine and batch size.

For each architecture prints parameters and multiply-adds per frame, then ms/frame at
batch 1, 8 and 64 for three engines:

* ``eager``: the plain eval-mode PyTorch model (NCHW-contiguous weights),
* ``channels_last``: ``TorchEngine``: channels_last weights, BatchNorm moved behind the
  max-pool where exact,
* ``onnxruntime``: ``OnnxEngine`` (same inference copy exported to ONNX in memory,
  intra-op threads = ``--threads``, no spinning),

and the max abs difference of the probabilities of each engine against ``eager``. Times are
the best of ``--rounds`` rounds (robust to other processes on a shared machine).
``--train`` also times ``train_classifier`` with default settings on a synthetic task of
10 episodes x 100 frames (the per-task budget is 5 minutes on 2 cores).

    .venv/bin/python benchmarks/classifier_speed.py [--archs cnn tcnn] [--threads 2] [--train]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from visreward.classifiers import ARCHITECTURES, build_model, count_params_macs, train_classifier
from visreward.classifiers.data import synthetic_dataset
from visreward.classifiers.engines import OnnxEngine, TorchEngine, inference_copy

BATCHES = (1, 8, 64)


def _randomize_bn(model: nn.Module, seed: int = 0) -> None:
    """Give BatchNorm layers trained-looking statistics (positive scales)."""
    g = torch.Generator().manual_seed(seed)
    for m in model.modules():
        if isinstance(m, nn.BatchNorm2d):
            n = m.num_features
            m.weight.data = 0.5 + torch.rand(n, generator=g)
            m.bias.data = 0.1 * torch.randn(n, generator=g)
            m.running_mean = 0.2 * torch.randn(n, generator=g)
            m.running_var = 0.5 + torch.rand(n, generator=g)


def _time(fn: Callable[[np.ndarray], object], frames: np.ndarray, rounds: int,
          min_seconds: float) -> float:
    """Best-of-``rounds`` ms per frame of ``fn(frames)``."""
    for _ in range(3):
        fn(frames)
    best = float("inf")
    for _ in range(rounds):
        n, start = 0, time.perf_counter()
        while True:
            fn(frames)
            n += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_seconds and n >= 2:
                break
        best = min(best, elapsed / n)
    return best * 1e3 / len(frames)


def _eager(model: nn.Module, threads: int) -> Callable[[np.ndarray], np.ndarray]:
    m = inference_copy(model, reorder_bn=False, channels_last=False)

    def run(frames: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return torch.sigmoid(m(torch.from_numpy(frames))[0]).numpy()

    return run


def bench_arch(name: str, threads: int, rounds: int, min_seconds: float) -> list[str]:
    torch.manual_seed(0)
    model = build_model(name).eval()
    _randomize_bn(model)
    params, macs = count_params_macs(model)
    engines = {"eager": _eager(model, threads),
               "channels_last": TorchEngine(model, threads),
               "onnxruntime": OnnxEngine(model, threads)}
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(max(BATCHES), 160, 160, 3), dtype=np.uint8)
    ref = engines["eager"](frames[:16])
    rows = []
    for ename, fn in engines.items():
        probs = fn(frames[:16])
        p = probs[0] if isinstance(probs, tuple) else probs
        diff = float(np.abs(np.asarray(p) - np.asarray(ref)).max())
        ms = [_time(fn, frames[:b], rounds, min_seconds) for b in BATCHES]
        rows.append(f"| {name} | {params / 1e3:.0f} k | {macs / 1e6:.1f} M | {ename} | "
                    + " | ".join(f"{v:.3f}" for v in ms) + f" | {diff:.1e} |")
        print(rows[-1], flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--archs", nargs="+", default=["cnn", "tcnn", "tcnn-paper", "fast",
                                                    "cnn-wide"])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--min-seconds", type=float, default=0.2)
    ap.add_argument("--train", action="store_true", help="also time default training")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} threads; ms/frame (best of "
          f"{args.rounds}); diff = max |p - p_eager| over 16 random frames\n")
    print("| arch | params | MACs/frame | engine | b=1 | b=8 | b=64 | max abs diff |")
    print("|---|---|---|---|---|---|---|---|")
    for name in args.archs:
        ARCHITECTURES.get(name)
        bench_arch(name, args.threads, args.rounds, args.min_seconds)
    if args.train:
        ds = synthetic_dataset(10, 100, seed=0)
        print("\n| arch | train s | epochs | best epoch | stop |\n|---|---|---|---|---|")
        for name in ("cnn", "tcnn", "fast"):
            start = time.perf_counter()
            _, h = train_classifier(ds, name, seed=0, num_threads=args.threads)
            print(f"| {name} | {time.perf_counter() - start:.0f} | {len(h.records)} | "
                  f"{h.best_epoch} | {h.stop_reason} |", flush=True)


if __name__ == "__main__":
    main()
