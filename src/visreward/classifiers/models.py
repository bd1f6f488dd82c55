"""Success-classifier architectures (CNN, T-CNN and a fast variant) for (160, 160, 3) frames.

Every model takes raw frames, ``(N, H, W, 3) uint8`` channels-last, and normalises them
itself (``float / 255``, then a ``permute`` to NCHW, which leaves the tensor in PyTorch's
``channels_last`` memory layout without a copy). ``forward`` returns ``(logit, progress)``:
the success logit ``(N,)`` and, for models with a timing head, the predicted task
completion ``t / (j - 1)`` as ``(N,)`` (``None`` otherwise).

Widths are configuration (:class:`ArchConfig`); :data:`ARCHITECTURES` names the sets in use:

* ``cnn``: six conv blocks, one conv layer, global average pooling (GAP), a linear success
  logit. Blocks 2 to 6 are the paper's (3x3 zero-padded conv, ReLU, BatchNorm, 2x2
  max-pool); the first is the same 2x2 stride-2 stem, with the same two coordinate channels,
  as ``tcnn``'s, so that CNN vs T-CNN compares the timing pathway and nothing else.
* ``tcnn``: shared blocks, then a classification and a timing pathway that, after each
  block, each concatenate the other's output; each pathway ends in conv + GAP and both
  heads (success logit, progress) read both pooled feature vectors. Its first shared block
  is a 2x2 stride-2 conv stem (ReLU, BatchNorm) instead of a 3x3 conv at full resolution
  plus max-pool (0.73 ms instead of 1.06 ms per frame at batch 1 on 2 cores), and it reads
  two coordinate channels besides RGB (``coords``): trained on Pendulum's 10 expert demos,
  without them it gave P = 0.62 to 0.96 to the pendulum hanging straight down (a vertical
  rod looks the same up or down once pooled), with them 0.08 to 0.15.
* ``cnn-wide``: the paper's CNN structure as written (six 3x3-conv blocks on RGB) at
  16-32-64-64-128-128 (96 M multiply-adds; about 1.2 ms per frame at batch 1 on 2 cores).
* ``tcnn-paper``: the T-CNN at the authors' widths (about 1.3 G multiply-adds per frame).
* ``fast``: a stride-4 4x4 patchify stem, four blocks and a progress head, about 1/4 of the
  default CNN's multiply-adds.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import torch
from torch import nn

from visreward.errors import ConfigError
from visreward.registry import Registry
from visreward.tasks.camera import IMAGE_SIZE

INPUT_NORMALIZATION: dict[str, Any] = {"dtype": "uint8", "layout": "NHWC", "scale": 1.0 / 255.0}
"""How every model maps its input: ``x.float() * scale``, NHWC -> NCHW inside the model."""


@dataclass(frozen=True)
class ArchConfig:
    """Widths and shape of one classifier architecture.

    Attributes:
        kind: ``"cnn"`` (one pathway) or ``"tcnn"`` (shared trunk, two cross-linked pathways).
        widths: output channels of the (shared, for ``tcnn``) conv blocks; each block halves
            the spatial size.
        pathway_widths: ``tcnn`` only: output channels of each pathway's blocks (both
            pathways use the same widths).
        head_width: channels of the last conv layer before GAP (per pathway for ``tcnn``).
        stem_stride: 1 for none; ``s > 1`` puts an ``s x s`` stride-``s`` conv (ReLU,
            BatchNorm) to ``widths[0]`` channels in front; the blocks then take ``widths[1:]``.
        progress_head: a linear progress output (always on for ``tcnn``).
        coords: append two normalised coordinate channels (x, y in [-1, 1]) to the frame
            before the first convolution (CoordConv, Liu et al. 2018), so that features can
            say *where* something is before global average pooling forgets it.
        image_size: side of the square input frames, pixels.
    """

    kind: Literal["cnn", "tcnn"] = "cnn"
    widths: tuple[int, ...] = (8, 16, 32, 64, 128, 128)
    pathway_widths: tuple[int, ...] = ()
    head_width: int = 128
    stem_stride: int = 1
    progress_head: bool = False
    coords: bool = False
    image_size: int = IMAGE_SIZE

    def __post_init__(self) -> None:
        if self.kind not in ("cnn", "tcnn"):
            raise ConfigError(f"architecture kind must be 'cnn' or 'tcnn', got {self.kind!r}")
        widths = tuple(int(w) for w in self.widths)
        pathway = tuple(int(w) for w in self.pathway_widths)
        object.__setattr__(self, "widths", widths)
        object.__setattr__(self, "pathway_widths", pathway)
        if not widths or any(w <= 0 for w in (*widths, *pathway, self.head_width)):
            raise ConfigError(f"widths must be positive and non-empty, got {self}")
        if self.kind == "tcnn" and not pathway:
            raise ConfigError("a 'tcnn' architecture needs pathway_widths")
        if self.kind == "cnn" and pathway:
            raise ConfigError("pathway_widths are for kind 'tcnn' only")
        if self.stem_stride < 1 or (self.stem_stride > 1 and len(widths) < 2):
            raise ConfigError(f"bad stem_stride {self.stem_stride} for widths {widths}")
        n_pools = len(widths) - (self.stem_stride > 1) + len(pathway)
        if self.image_size // self.stem_stride // 2**n_pools < 1:
            raise ConfigError(f"{n_pools} poolings leave nothing of a {self.image_size}px image")

    @property
    def has_progress(self) -> bool:
        return self.kind == "tcnn" or self.progress_head

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["widths"], d["pathway_widths"] = list(self.widths), list(self.pathway_widths)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ArchConfig:
        try:
            d = dict(d)
            d["widths"] = tuple(d["widths"])
            d["pathway_widths"] = tuple(d.get("pathway_widths", ()))
            return cls(**d)
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"malformed architecture config {d!r}: {exc}") from None


ARCHITECTURES: Registry[ArchConfig] = Registry("classifier architecture")
ARCHITECTURES.register(
    "cnn", ArchConfig(kind="cnn", widths=(8, 16, 32, 64, 128, 128), stem_stride=2, coords=True))
ARCHITECTURES.register(
    "cnn-wide", ArchConfig(kind="cnn", widths=(16, 32, 64, 64, 128, 128)))
ARCHITECTURES.register(
    "tcnn", ArchConfig(kind="tcnn", widths=(8, 16, 32, 64), pathway_widths=(64, 64),
                       head_width=64, stem_stride=2, coords=True))
ARCHITECTURES.register(
    "tcnn-s4", ArchConfig(kind="tcnn", widths=(8, 16, 32, 64), pathway_widths=(64, 64),
                          head_width=64, stem_stride=4, coords=True))
ARCHITECTURES.register(
    "tcnn-paper", ArchConfig(kind="tcnn", widths=(64, 128, 256, 256), pathway_widths=(128, 64),
                             head_width=64))
ARCHITECTURES.register(
    "fast", ArchConfig(kind="cnn", widths=(8, 16, 32, 64, 128), head_width=96, stem_stride=4,
                       progress_head=True))

def resolve_arch(arch: str | ArchConfig) -> tuple[str, ArchConfig]:
    """``(name, config)`` for a registered name or an explicit config (named ``"custom"``)."""
    if isinstance(arch, ArchConfig):
        return "custom", arch
    return arch, ARCHITECTURES.get(arch)


class CoordConv2d(nn.Conv2d):
    """A convolution of the frame with two coordinate channels appended (x, y in [-1, 1];
    CoordConv, Liu et al. 2018): its weight has ``c_in + 2`` input channels, as the
    convolution of ``cat([frame, grid])`` has, but the grid's part, the same for every
    frame, is convolved once per call on the (1, 2, S, S) grid and added (a convolution is a
    sum over its input channels; zero padding pads both parts alike). So the coordinates
    are never copied per frame: that copy and the concatenation took about 40% of the
    stride-4 T-CNN's forward. The same function as before; its rounding differs (~1e-7).

    (N, c_in, S, S) -> (N, c_out, S', S'), S the ``image_size`` of the grid.
    """

    def __init__(self, c_in: int, c_out: int, kernel_size: int, image_size: int,
                 **kwargs: Any) -> None:
        super().__init__(c_in + 2, c_out, kernel_size, **kwargs)
        ax = torch.linspace(-1.0, 1.0, image_size)
        yy, xx = torch.meshgrid(ax, ax, indexing="ij")
        self.grid: torch.Tensor
        self.register_buffer("grid", torch.stack([xx, yy])[None], persistent=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        w = self.weight
        frame = self._conv_forward(x, w[:, :-2], self.bias)
        return frame + self._conv_forward(self.grid, w[:, -2:], None)


def conv_block(c_in: int, c_out: int, conv: nn.Conv2d | None = None) -> nn.Sequential:
    """3x3 zero-padded conv (``conv`` if given: the first block's :class:`CoordConv2d`),
    ReLU, BatchNorm, 2x2 max-pool.

    (N, c_in, H, W) -> (N, c_out, H // 2, W // 2).
    """
    return nn.Sequential(
        conv or nn.Conv2d(c_in, c_out, 3, padding=1),
        nn.ReLU(inplace=True),
        nn.BatchNorm2d(c_out),
        nn.MaxPool2d(2),
    )


def _head_conv(c_in: int, c_out: int) -> nn.Sequential:
    """The last conv layer of a pathway, then GAP: (N, c_in, h, w) -> (N, c_out)."""
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, padding=1),
        nn.ReLU(inplace=True),
        nn.AdaptiveAvgPool2d(1),
        nn.Flatten(),
    )


def _trunk(cfg: ArchConfig) -> tuple[nn.Sequential, int]:
    """Stem (if any) and the (shared) conv blocks; returns the module and its output channels."""
    layers: list[nn.Module] = []
    c, widths = 3, cfg.widths

    def first(c_out: int, k: int, **kw: Any) -> nn.Conv2d:
        if cfg.coords:
            return CoordConv2d(c, c_out, k, cfg.image_size, **kw)
        return nn.Conv2d(c, c_out, k, **kw)

    if cfg.stem_stride > 1:
        s = cfg.stem_stride
        layers += [first(widths[0], s, stride=s), nn.ReLU(inplace=True),
                   nn.BatchNorm2d(widths[0])]
        c, widths = widths[0], widths[1:]
    for w in widths:  # the first conv reads the frame: with no stem, the first block's
        layers.append(conv_block(c, w, None if layers else first(w, 3, padding=1)))
        c = w
    return nn.Sequential(*layers), c


class _Classifier(nn.Module):
    """Common input handling: (N, H, W, 3) uint8 -> (N, 3, H, W) float in [0, 1]."""

    def __init__(self, cfg: ArchConfig) -> None:
        super().__init__()
        self.cfg = cfg

    def normalize(self, frames: torch.Tensor) -> torch.Tensor:
        """(N, H, W, 3) uint8 -> (N, 3, H, W) float32 in [0, 1] (channels_last strides: the
        frame is converted and scaled in place in its own layout, then permuted as a view;
        3x faster than scaling the permuted frame). The coordinate channels are the first
        convolution's (:class:`CoordConv2d`)."""
        x = frames.to(torch.float32, copy=True)  # a copy: the caller's tensor is kept
        return x.mul_(INPUT_NORMALIZATION["scale"]).permute(0, 3, 1, 2)


class CNNClassifier(_Classifier):
    """The standard CNN (optionally with a progress head); see the module docstring."""

    def __init__(self, cfg: ArchConfig) -> None:
        super().__init__(cfg)
        self.features, c = _trunk(cfg)
        self.head = _head_conv(c, cfg.head_width)
        self.success = nn.Linear(cfg.head_width, 1)
        self.progress = nn.Linear(cfg.head_width, 1) if cfg.progress_head else None

    def embed(self, frames: torch.Tensor) -> torch.Tensor:
        """The trunk: frames (N, H, W, 3) uint8 -> its last feature map (N, C, h, w)."""
        return self.features(self.normalize(frames))

    def from_embedding(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The rest of ``forward`` on :meth:`embed`'s output: (logit (N,), progress or None)."""
        z = self.head(x)
        prog = None if self.progress is None else self.progress(z).squeeze(1)
        return self.success(z).squeeze(1), prog

    def success_tail(self) -> list[nn.Module]:
        """The modules after :meth:`embed` that the success logit reads (and the progress
        head does not): what a refinement of the success decision trains."""
        return [self.head, self.success] if self.progress is None else [self.success]

    def progress_tail(self) -> list[nn.Module]:
        """The modules after :meth:`embed` that a refinement of the progress head trains:
        the head conv and both output layers (the success layer too: it reads the same
        conv, so a refinement of progress keeps it fitted). Needs the progress head."""
        if self.progress is None:
            raise ValueError("this CNN has no progress head")
        return [self.head, self.success, self.progress]

    def forward(self, frames: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """frames (N, H, W, 3) uint8 -> (success logit (N,), progress (N,) or None)."""
        return self.from_embedding(self.embed(frames))


class TCNNClassifier(_Classifier):
    """The time-based CNN: shared trunk, then cross-linked classification and timing paths."""

    def __init__(self, cfg: ArchConfig) -> None:
        super().__init__(cfg)
        self.shared, c = _trunk(cfg)
        self.cls_blocks, self.tim_blocks = nn.ModuleList(), nn.ModuleList()
        c_in = c
        for w in cfg.pathway_widths:
            self.cls_blocks.append(conv_block(c_in, w))
            self.tim_blocks.append(conv_block(c_in, w))
            c_in = 2 * w  # own output concatenated with the other pathway's
        self.cls_head = _head_conv(c_in, cfg.head_width)
        self.tim_head = _head_conv(c_in, cfg.head_width)
        self.success = nn.Linear(2 * cfg.head_width, 1)
        self.progress = nn.Linear(2 * cfg.head_width, 1)

    def embed(self, frames: torch.Tensor) -> torch.Tensor:
        """Trunk and both pathways: frames (N, H, W, 3) uint8 -> the classification
        pathway's last input (N, 2w, h, w): its own features, then the timing pathway's
        (the timing pathway's input is the same channels with the halves swapped)."""
        x = self.shared(self.normalize(frames))
        c = t = x
        for cls_block, tim_block in zip(self.cls_blocks, self.tim_blocks, strict=True):
            c_out, t_out = cls_block(c), tim_block(t)
            c, t = torch.cat([c_out, t_out], dim=1), torch.cat([t_out, c_out], dim=1)
        return c

    def from_embedding(self, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The rest of ``forward`` on :meth:`embed`'s output: (logit (N,), progress (N,))."""
        half = c.shape[1] // 2
        t = torch.cat([c[:, half:], c[:, :half]], dim=1)
        z = torch.cat([self.cls_head(c), self.tim_head(t)], dim=1)
        return self.success(z).squeeze(1), self.progress(z).squeeze(1)

    def success_tail(self) -> list[nn.Module]:
        """The modules after :meth:`embed` that a refinement of the success decision trains:
        the classification pathway's head conv and the success layer. The progress layer
        reads the classification head too, so its output moves with them (refinement is
        for rewards of the success head)."""
        return [self.cls_head, self.success]

    def progress_tail(self) -> list[nn.Module]:
        """The modules after :meth:`embed` that a refinement of the progress head trains:
        both pathways' head convs and both output layers (each layer reads both convs, so
        the success layer is kept fitted alongside)."""
        return [self.cls_head, self.tim_head, self.success, self.progress]

    def forward(self, frames: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """frames (N, H, W, 3) uint8 -> (success logit (N,), progress (N,))."""
        return self.from_embedding(self.embed(frames))


def build_model(arch: str | ArchConfig) -> nn.Module:
    """A freshly initialised model for a registered name or an :class:`ArchConfig`."""
    _, cfg = resolve_arch(arch)
    return TCNNClassifier(cfg) if cfg.kind == "tcnn" else CNNClassifier(cfg)


def count_params_macs(arch: str | ArchConfig | nn.Module) -> tuple[int, int]:
    """``(parameters, multiply-adds per frame)`` of a model, counted with forward hooks on
    its conv and linear layers (a batch-1 forward at the configured image size)."""
    model = arch if isinstance(arch, nn.Module) else build_model(arch)
    cfg: ArchConfig = model.cfg  # type: ignore[assignment]
    macs = 0

    def hook(mod: nn.Module, inputs: tuple[torch.Tensor, ...], out: torch.Tensor) -> None:
        nonlocal macs
        if isinstance(mod, nn.Conv2d):
            k = mod.kernel_size[0] * mod.kernel_size[1] * mod.in_channels // mod.groups
            macs += out.numel() * k
        elif isinstance(mod, nn.Linear):
            macs += out.numel() * mod.in_features

    handles = [m.register_forward_hook(hook) for m in model.modules()
               if isinstance(m, nn.Conv2d | nn.Linear)]
    was_training = model.training
    model.eval()
    try:
        with torch.inference_mode():
            model(torch.zeros(1, cfg.image_size, cfg.image_size, 3, dtype=torch.uint8))
    finally:
        for h in handles:
            h.remove()
        model.train(was_training)
    params = sum(p.numel() for p in model.parameters())
    return params, macs
