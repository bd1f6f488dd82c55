"""Inference engines: a plain PyTorch one (always works) and an onnxruntime one (faster).

Both take ``(N, H, W, 3) uint8`` numpy frames and return ``(probability (N,) float32,
progress (N,) float32 or None)``. Both run an inference copy of the model made by
:func:`inference_copy`: eval mode, ``channels_last`` weights, and each block's BatchNorm
moved behind its max-pool where that is exact (all BatchNorm scales positive: an increasing
per-channel affine map commutes with ``max``), which applies it to 4x fewer values.

Engines, measured on a 2-core Xeon with ``benchmarks/classifier_speed.py`` (2 threads):
onnxruntime is the fastest at batch 1, 8 and 64 for every registered architecture (default
``cnn`` 0.95 ms/frame at batch 1 against 1.3 for PyTorch channels_last and 1.6 for eager),
and it stays near that when other processes load the cores, where PyTorch's spinning OpenMP
threads slow down by 100x at small batches. So ``"auto"`` picks onnxruntime and falls back
to PyTorch with a warning when the export or the session fails. Give PyTorch one thread
(``num_threads=1``) when it shares the cores with an RL learner.
"""

from __future__ import annotations

import copy
import io
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Literal

import numpy as np
import torch
from torch import nn

from visreward.errors import ConfigError

EngineName = Literal["torch", "onnx", "auto"]
ENGINES = ("torch", "onnx", "auto")
EngineFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray | None]]


@contextmanager
def torch_threads(num_threads: int | None) -> Iterator[None]:
    """Run the body with ``torch.set_num_threads(num_threads)``; restore the old count after."""
    old = torch.get_num_threads()
    if num_threads is not None and num_threads != old:
        torch.set_num_threads(num_threads)
    try:
        yield
    finally:
        if torch.get_num_threads() != old:
            torch.set_num_threads(old)


def inference_copy(model: nn.Module, *, reorder_bn: bool = True,
                   channels_last: bool = True) -> nn.Module:
    """An eval-mode deep copy of ``model`` for inference (see the module docstring)."""
    m = copy.deepcopy(model).eval()
    if reorder_bn:
        for mod in m.modules():
            if (isinstance(mod, nn.Sequential) and len(mod) == 4
                    and isinstance(mod[2], nn.BatchNorm2d) and isinstance(mod[3], nn.MaxPool2d)):
                bn = mod[2]
                assert bn.running_var is not None and bn.weight is not None
                scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                if bool((scale > 0).all()):
                    mod[2], mod[3] = mod[3], bn
    if channels_last:
        m = m.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
    for p in m.parameters():
        p.requires_grad_(False)
    return m


class _ProbModule(nn.Module):
    """Wraps a classifier so it outputs ``(sigmoid(logit), progress)`` (ONNX export), and
    with ``embedding`` the trunk's output (``model.embed``) last."""

    def __init__(self, model: nn.Module, embedding: bool = False) -> None:
        super().__init__()
        self.model = model
        self.embedding = embedding

    def forward(self, frames: torch.Tensor) -> tuple[torch.Tensor, ...]:
        if self.embedding:
            emb = self.model.embed(frames)  # type: ignore[operator]
            logit, progress = self.model.from_embedding(emb)  # type: ignore[operator]
        else:
            logit, progress = self.model(frames)
        prob = torch.sigmoid(logit)
        out = (prob,) if progress is None else (prob, progress)
        return (*out, emb) if self.embedding else out


class TorchEngine:
    """PyTorch inference under ``torch.inference_mode`` with ``num_threads`` threads, on
    ``device`` (the CPU unless given: :func:`visreward.devices.torch_device` picks a GPU)."""

    name = "torch"

    def __init__(self, model: nn.Module, num_threads: int | None = None, *,
                 channels_last: bool = True, reorder_bn: bool = True,
                 device: str = "cpu") -> None:
        self.model = inference_copy(model, reorder_bn=reorder_bn,
                                    channels_last=channels_last).to(device)
        self.num_threads, self.device = num_threads, device

    def __call__(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """frames (N, H, W, 3) uint8 -> (probability (N,), progress (N,) or None) float32."""
        prob, prog, _ = self.run_all(frames, embedding=False)
        return prob, prog

    def run_all(self, frames: np.ndarray, embedding: bool = True
                ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Like ``__call__``, plus the trunk's output ``model.embed`` (N, C, h, w) float32."""
        with torch_threads(self.num_threads), torch.inference_mode():
            x = torch.from_numpy(frames).to(self.device)
            emb = self.model.embed(x) if embedding else None  # type: ignore[operator]
            logit, progress = (self.model.from_embedding(emb)  # type: ignore[operator]
                               if emb is not None else self.model(x))
            prob = _numpy(torch.sigmoid(logit))
            prog = None if progress is None else _numpy(progress)
            e = None if emb is None else _numpy(emb.contiguous())
        return prob, prog, e


def _numpy(t: torch.Tensor) -> np.ndarray:
    return t.cpu().numpy().astype(np.float32, copy=False)


class OnnxEngine:
    """onnxruntime inference of the model exported to ONNX in memory.

    The session uses ``num_threads`` intra-op threads, one inter-op thread, and
    ``session.intra_op.allow_spinning = "0"`` so idle worker threads sleep instead of
    spinning, which would starve an RL learner sharing the cores.
    """

    name = "onnx"

    def __init__(self, model: nn.Module, num_threads: int | None = None, *,
                 image_size: int = 160, embedding: bool = False) -> None:
        import onnxruntime as ort

        wrapped = _ProbModule(inference_copy(model, channels_last=False), embedding).eval()
        example = torch.zeros(1, image_size, image_size, 3, dtype=torch.uint8)
        self.embedding = embedding
        self.has_progress = len(wrapped(example)) - embedding == 2
        names = ["probability", "progress"] if self.has_progress else ["probability"]
        if embedding:
            names.append("embedding")
        buf = io.BytesIO()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(
                wrapped, (example,), buf,  # type: ignore[arg-type]
                input_names=["frames"], output_names=names,
                dynamic_axes={"frames": {0: "batch"}, **{n: {0: "batch"} for n in names}},
                opset_version=17, dynamo=False,
            )
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = int(num_threads or torch.get_num_threads())
        opts.inter_op_num_threads = 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
        opts.add_session_config_entry("session.inter_op.allow_spinning", "0")
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        opts.log_severity_level = 3
        self.session = ort.InferenceSession(buf.getvalue(), opts,
                                            providers=["CPUExecutionProvider"])
        self.num_threads = opts.intra_op_num_threads

    def __call__(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """frames (N, H, W, 3) uint8 -> (probability (N,), progress (N,) or None) float32."""
        prob, prog, _ = self.run_all(frames)
        return prob, prog

    def run_all(self, frames: np.ndarray, embedding: bool = True
                ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Like ``__call__``, plus the trunk's output (N, C, h, w) float32 when this engine
        was built with ``embedding=True`` (else ``None``)."""
        outs = self.session.run(None, {"frames": np.ascontiguousarray(frames)})
        prob = np.asarray(outs[0], dtype=np.float32)
        prog = np.asarray(outs[1], dtype=np.float32) if self.has_progress else None
        emb = np.asarray(outs[-1], dtype=np.float32) if self.embedding else None
        return prob, prog, emb


def make_engine(model: nn.Module, engine: str = "auto", num_threads: int | None = None,
                *, image_size: int = 160, embedding: bool = False) -> TorchEngine | OnnxEngine:
    """Build the named engine; ``"auto"`` takes PyTorch on the GPU where
    :func:`~visreward.devices.torch_device` finds one, else tries onnxruntime (CPU), then
    plain PyTorch."""
    from visreward.devices import torch_device

    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {ENGINES}, got {engine!r}")
    if num_threads is not None and num_threads < 1:
        raise ConfigError(f"num_threads must be >= 1, got {num_threads}")
    device = torch_device()
    if engine != "onnx" and device != "cpu":
        return TorchEngine(model, num_threads, device=device)
    if engine in ("onnx", "auto"):
        try:
            return OnnxEngine(model, num_threads, image_size=image_size, embedding=embedding)
        except Exception as exc:  # any export/session failure: fall back when allowed
            if engine == "onnx":
                raise ConfigError(f"the onnxruntime engine is unavailable: {exc}") from exc
            warnings.warn(f"onnxruntime engine unavailable ({exc}); using PyTorch",
                          RuntimeWarning, stacklevel=2)
    return TorchEngine(model, num_threads)
