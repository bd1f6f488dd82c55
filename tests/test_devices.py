"""The GPU path, on the CPU: ``VISREWARD_DEVICE`` is checked, a machine without a GPU
computes exactly what it did, and the classifier and SB3 follow the chosen device."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from visreward.classifiers import train_classifier
from visreward.classifiers.engines import make_engine
from visreward.cli import main
from visreward.devices import DEVICE_ENV, devices, hold_jax_to_cpu, requested, torch_device
from visreward.errors import ConfigError
from visreward.provenance import provenance

from .classifiers.helpers import FAST_TRAIN, TINY_TCNN, make_dataset

NO_GPU = not torch.cuda.is_available()


def test_the_device_is_checked_with_one_clear_error(monkeypatch, capsys):
    monkeypatch.delenv(DEVICE_ENV, raising=False)
    assert requested() == "auto"
    monkeypatch.setenv(DEVICE_ENV, "tpu")
    with pytest.raises(ConfigError, match=r"VISREWARD_DEVICE='tpu'.*auto, cpu, cuda"):
        requested()
    assert main(["tasks"]) == 2  # before any work
    assert "VISREWARD_DEVICE='tpu'" in capsys.readouterr().err


@pytest.mark.skipif(not NO_GPU, reason="this machine has a GPU")
def test_without_a_gpu_auto_is_the_cpu_and_cuda_an_error(monkeypatch):
    monkeypatch.setenv(DEVICE_ENV, "auto")
    assert torch_device() == "cpu"
    monkeypatch.setenv(DEVICE_ENV, "cuda")
    with pytest.raises(ConfigError, match="sees no GPU"):
        torch_device()
    monkeypatch.setenv(DEVICE_ENV, "cpu")
    assert torch_device() == "cpu"
    assert provenance()["devices"] == devices() and devices()["torch"] == "cpu"


def test_cpu_holds_jax_to_the_cpu_and_auto_leaves_it(monkeypatch):
    monkeypatch.delenv("JAX_PLATFORMS", raising=False)
    monkeypatch.setenv(DEVICE_ENV, "auto")
    hold_jax_to_cpu()
    import os

    assert "JAX_PLATFORMS" not in os.environ
    monkeypatch.setenv(DEVICE_ENV, "cpu")
    hold_jax_to_cpu()
    assert os.environ["JAX_PLATFORMS"] == "cpu"


def test_the_classifier_trains_and_infers_on_the_chosen_device(monkeypatch):
    """Forced to the CPU and left to ``auto``, the same seed gives the same classifier
    (here both are the CPU; on a GPU machine ``auto`` trains there) and its engine runs
    on that device."""
    ds = make_dataset(4, seed=1)
    out = {}
    for choice in ("cpu", "auto"):
        monkeypatch.setenv(DEVICE_ENV, choice)
        clf, hist = train_classifier(ds, TINY_TCNN, seed=0, **{**FAST_TRAIN, "epochs": 2})
        assert next(clf.model.parameters()).device.type == "cpu"  # saved from the CPU
        engine = make_engine(clf.model, "torch")
        assert engine.device == torch_device()
        prob, _ = engine(ds.frame_set().frames[:8])
        out[choice] = (hist.records[-1]["train_loss"], prob)
    if NO_GPU:
        assert out["cpu"][0] == out["auto"][0]
        np.testing.assert_array_equal(out["cpu"][1], out["auto"][1])
