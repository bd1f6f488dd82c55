"""Architectures: shapes, input normalisation, multiply-add counts, registry errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from visreward.classifiers import ARCHITECTURES, ArchConfig, build_model, count_params_macs
from visreward.classifiers.engines import inference_copy
from visreward.errors import ConfigError, UnknownNameError

from .helpers import TINY_CNN, TINY_FAST, TINY_TCNN


@pytest.mark.parametrize("cfg", [TINY_CNN, TINY_TCNN, TINY_FAST], ids=["cnn", "tcnn", "fast"])
def test_forward_shapes(cfg: ArchConfig) -> None:
    model = build_model(cfg).eval()
    logit, progress = model(torch.zeros(3, 160, 160, 3, dtype=torch.uint8))
    assert logit.shape == (3,)
    assert (progress is not None) == cfg.has_progress
    if progress is not None:
        assert progress.shape == (3,)


def test_normalize_permutes_channels_not_reshape() -> None:
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(2, 160, 160, 3), dtype=np.uint8)
    x = build_model(TINY_CNN).normalize(torch.from_numpy(frames))
    assert x.shape == (2, 3, 160, 160) and x.dtype == torch.float32
    for c in range(3):
        np.testing.assert_allclose(x[:, c].numpy(), frames[..., c] / 255.0, rtol=1e-6)


def test_registered_macs() -> None:
    macs = {name: count_params_macs(name)[1] for name in ("cnn", "cnn-wide", "tcnn", "fast")}
    assert 30e6 < macs["cnn"] < 50e6
    assert 90e6 < macs["cnn-wide"] < 100e6
    assert macs["fast"] <= macs["cnn"] / 4
    assert abs(macs["tcnn"] - macs["cnn"]) / macs["cnn"] < 0.1
    # analytic check of a full-resolution first conv (no stem): 160*160*8 outputs x 27 MACs
    first = ArchConfig(widths=(8,), head_width=1)
    _, first_macs = count_params_macs(first)
    head_macs = 80 * 80 * 1 * 8 * 9 + 1
    assert first_macs == 160 * 160 * 8 * 27 + head_macs


def test_paper_widths_registered() -> None:
    cfg = ARCHITECTURES.get("tcnn-paper")
    assert cfg.widths == (64, 128, 256, 256) and cfg.pathway_widths == (128, 64)


def test_unknown_arch_suggests_closest() -> None:
    with pytest.raises(UnknownNameError, match="tcnn"):
        build_model("tcnnn")


@pytest.mark.parametrize("kwargs", [
    dict(kind="rnn"), dict(widths=()), dict(widths=(8, -1)), dict(kind="tcnn"),
    dict(kind="cnn", pathway_widths=(8,)), dict(widths=(8,) * 9),
])
def test_bad_arch_config(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        ArchConfig(**kwargs)


def test_arch_config_round_trip() -> None:
    assert ArchConfig.from_dict(TINY_TCNN.to_dict()) == TINY_TCNN


@pytest.mark.parametrize("cfg", [TINY_CNN, TINY_TCNN], ids=["cnn", "tcnn"])
def test_inference_copy_is_exact(cfg: ArchConfig) -> None:
    torch.manual_seed(0)
    model = build_model(cfg).eval()
    for m in model.modules():  # non-trivial statistics, positive and negative scales
        if isinstance(m, nn.BatchNorm2d):
            m.weight.data.uniform_(-1.0, 1.5)
            m.running_mean.uniform_(-0.2, 0.2)
            m.running_var.uniform_(0.5, 2.0)
    fast = inference_copy(model)
    x = torch.randint(0, 256, (4, 160, 160, 3), dtype=torch.uint8)
    with torch.inference_mode():
        a, b = model(x)[0], fast(x)[0]
    torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-5)


def test_coordinate_channels() -> None:
    """``coords``: x and y in [-1, 1] behind the RGB channels, exact in the inference copy
    and the same under onnxruntime."""
    from dataclasses import replace

    import torch.nn.functional as F

    from visreward.classifiers.engines import OnnxEngine
    from visreward.classifiers.models import CoordConv2d

    cfg = replace(TINY_TCNN, coords=True)
    model = build_model(cfg).eval()
    frames = torch.randint(0, 256, (2, 160, 160, 3), dtype=torch.uint8)
    x = model.normalize(frames)
    assert x.shape == (2, 3, 160, 160)
    (conv,) = [m for m in model.modules() if isinstance(m, CoordConv2d)]
    grid = conv.grid
    assert grid[0, 0, 0, 0] == -1 and grid[0, 0, 0, -1] == 1  # x grows along the width
    assert grid[0, 1, 0, 0] == -1 and grid[0, 1, -1, 0] == 1  # y grows down the height
    # the first convolution is the convolution of the frame with the grid appended
    with torch.inference_mode():
        cat = torch.cat([x, grid.expand(2, -1, -1, -1)], dim=1)
        ref = F.conv2d(cat, conv.weight, conv.bias, conv.stride, conv.padding)
        torch.testing.assert_close(conv(x), ref, rtol=1e-5, atol=1e-5)
    assert ArchConfig.from_dict(cfg.to_dict()) == cfg
    with torch.inference_mode():
        ref = torch.sigmoid(model(frames)[0]).numpy()
        torch.testing.assert_close(inference_copy(model)(frames)[0], model(frames)[0])
    probs, _ = OnnxEngine(model)(frames.numpy())
    np.testing.assert_allclose(probs, ref, atol=1e-5)
