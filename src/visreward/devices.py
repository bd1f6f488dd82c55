"""Where the tensors live: a GPU when one is present, the CPU otherwise.

``VISREWARD_DEVICE`` chooses: ``auto`` (the default: CUDA when PyTorch sees a GPU), ``cpu``
(never a GPU, also for JAX) or ``cuda`` (a GPU or one clear error). PyTorch's side (the
classifier's training and inference, SB3's networks) follows :func:`torch_device`; JAX (SBX)
picks its own backend, a GPU when a CUDA jaxlib is installed, and ``cpu`` holds it to the CPU
(:func:`hold_jax_to_cpu`, before JAX's first import). On a machine without a GPU every
choice but ``cuda`` is the CPU, so runs there compute what they always did.
"""

from __future__ import annotations

import os
import sys
from typing import Any

from visreward.errors import ConfigError

DEVICE_ENV = "VISREWARD_DEVICE"
CHOICES = ("auto", "cpu", "cuda")


def requested() -> str:
    """The device ``VISREWARD_DEVICE`` asks for (``auto`` when unset), checked."""
    value = os.environ.get(DEVICE_ENV, "auto").strip().lower() or "auto"
    if value not in CHOICES:
        raise ConfigError(f"{DEVICE_ENV}={os.environ[DEVICE_ENV]!r} is not a device; "
                          f"choose one of {', '.join(CHOICES)}")
    return value


def torch_device() -> str:
    """``"cuda"`` or ``"cpu"``: where PyTorch's tensors go (see the module docstring)."""
    want = requested()
    if want == "cpu":
        return "cpu"
    import torch

    if torch.cuda.is_available():
        return "cuda"
    if want == "cuda":
        raise ConfigError(f"{DEVICE_ENV}=cuda, but PyTorch sees no GPU here (torch "
                          f"{torch.__version__}, CUDA build {torch.version.cuda}); unset it "
                          f"or choose cpu")
    return "cpu"


def hold_jax_to_cpu() -> None:
    """With ``VISREWARD_DEVICE=cpu``, keep JAX on the CPU (``JAX_PLATFORMS``); call it
    before JAX is first imported. A platform the user set is kept."""
    if requested() == "cpu":
        os.environ.setdefault("JAX_PLATFORMS", "cpu")


def devices() -> dict[str, Any]:
    """What this process computes on, for provenance: PyTorch's device and, when JAX is
    already imported (an SBX run), its backend."""
    out: dict[str, Any] = {"requested": requested(), "torch": torch_device()}
    if "jax" in sys.modules:
        out["jax"] = sys.modules["jax"].default_backend()
    return out
