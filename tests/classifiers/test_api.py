"""SuccessClassifier: checkpoint round trip, engines, input checks, bad files, mismatches."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from visreward.classifiers import SuccessClassifier, TrainHistory
from visreward.classifiers.checkpoint import FORMAT_NAME
from visreward.classifiers.engines import OnnxEngine
from visreward.demos.dataset import DemoDataset
from visreward.errors import CheckpointError, ConfigError

from .helpers import CAMERA

Trained = tuple[SuccessClassifier, TrainHistory]


@pytest.fixture(scope="module")
def saved(tiny_tcnn: Trained, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tiny_tcnn[0].save(tmp_path_factory.mktemp("ckpt") / "tcnn.pt")


def test_round_trip_identical(tiny_tcnn: Trained, saved: Path, test_ds: DemoDataset) -> None:
    clf = tiny_tcnn[0]
    frames = test_ds.frame_set().frames
    loaded = SuccessClassifier.load(saved, engine="torch")
    clf.set_engine("torch")
    np.testing.assert_array_equal(loaded.predict(frames), clf.predict(frames))
    np.testing.assert_array_equal(loaded.predict_progress(frames), clf.predict_progress(frames))
    assert loaded.metadata == clf.metadata
    assert not list(saved.parent.glob(".*.tmp*"))  # the atomic write left no temp file


def test_predict_contract(saved: Path, test_ds: DemoDataset) -> None:
    clf = SuccessClassifier.load(saved, engine="torch")
    frames = test_ds.frame_set().frames[:5]
    p = clf.predict(frames)
    assert p.shape == (5,) and p.dtype == np.float32
    # the probabilities of the stored model itself, in eval mode, without the engine's
    # inference copy (BatchNorm moved behind the pool, channels_last)
    with torch.inference_mode():
        logit, _ = clf.model.eval()(torch.from_numpy(frames))
    np.testing.assert_allclose(p, torch.sigmoid(logit).numpy(), rtol=1e-5, atol=1e-6)
    assert clf.classify(frames).dtype == bool
    assert clf.predict(frames[:0]).shape == (0,)
    assert not clf.model.training


def test_engines_agree(saved: Path, test_ds: DemoDataset) -> None:
    frames = test_ds.frame_set().frames[:9]
    torch_clf = SuccessClassifier.load(saved, engine="torch", num_threads=1)
    onnx_clf = SuccessClassifier.load(saved, engine="onnx", num_threads=1)
    np.testing.assert_allclose(onnx_clf.predict(frames), torch_clf.predict(frames), atol=1e-5)
    np.testing.assert_allclose(onnx_clf.predict_progress(frames),
                               torch_clf.predict_progress(frames), atol=1e-5)
    # the default ("auto") takes onnxruntime, a dependency of visreward, without falling
    # back to PyTorch (which it would do with a RuntimeWarning)
    auto = SuccessClassifier.load(saved, num_threads=1)
    assert auto.engine_name == "auto"
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message="onnxruntime engine unavailable")
        assert isinstance(auto.engine, OnnxEngine) and auto.engine.name == "onnx"
    np.testing.assert_allclose(auto.predict(frames), torch_clf.predict(frames), atol=1e-5)
    np.testing.assert_allclose(auto.predict_progress(frames),
                               torch_clf.predict_progress(frames), atol=1e-5)
    with pytest.raises(ConfigError):
        SuccessClassifier.load(saved, engine="tensorrt")


@pytest.mark.parametrize("bad, what", [
    (np.zeros((2, 160, 160, 3), np.float32), "dtype float32"),
    (np.zeros((160, 160, 3), np.uint8), r"shape \(160, 160, 3\)"),
    (np.zeros((2, 3, 160, 160), np.uint8), "shape"),
    (np.zeros((2, 80, 80, 3), np.uint8), "shape"),
    ([[0]], "list"),
])
def test_bad_frames(saved: Path, bad: object, what: str) -> None:
    clf = SuccessClassifier.load(saved, engine="torch")
    with pytest.raises(ValueError, match=r"expected frames of shape \(N, 160, 160, 3\)") as e:
        clf.predict(bad)  # type: ignore[arg-type]
    assert e.match(what)


def test_no_progress_head(tiny_fast: Trained) -> None:
    assert tiny_fast[0].has_progress  # the fast variant has one
    from visreward.classifiers import build_model

    from .helpers import TINY_CNN
    clf = SuccessClassifier.from_model(build_model(TINY_CNN), arch="custom",
                                       task={"name": "x", "camera": None})
    with pytest.raises(ConfigError, match="no progress head"):
        clf.predict_progress(np.zeros((1, 160, 160, 3), np.uint8))


def test_corrupt_and_foreign_files(saved: Path, tmp_path: Path) -> None:
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(saved.read_bytes()[: saved.stat().st_size // 2])
    noise = tmp_path / "noise.pt"
    noise.write_bytes(np.random.default_rng(0).bytes(4096))
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3), "epoch": 4}, foreign)
    tensor = tmp_path / "tensor.pt"
    torch.save(torch.zeros(3), tensor)
    wrong_version = tmp_path / "v99.pt"
    payload = torch.load(saved, weights_only=True)
    torch.save({**payload, "format_version": 99}, wrong_version)
    bad_weights = tmp_path / "bad_weights.pt"
    torch.save({**payload, "state_dict": {"x": torch.zeros(1)}}, bad_weights)
    for path, msg in [(truncated, "not a readable"), (noise, "not a readable"),
                      (foreign, "not a visreward"), (tensor, "not a visreward"),
                      (wrong_version, "version 99"), (bad_weights, "do not fit"),
                      (tmp_path / "missing.pt", "does not exist")]:
        with pytest.raises(CheckpointError, match=msg):
            SuccessClassifier.load(path)
    assert payload["format"] == FORMAT_NAME


def test_task_and_camera_mismatch(saved: Path) -> None:
    clf = SuccessClassifier.load(saved, engine="torch")
    clf.check_compatible("synthetic", dict(CAMERA))
    clf.check_compatible("synthetic", {**CAMERA, "lookat": (0.0, 0.0, 1e-12)})  # tuple, ~equal
    with pytest.raises(CheckpointError, match="task 'synthetic', not 'reacher'"):
        clf.check_compatible("reacher", dict(CAMERA))
    with pytest.raises(CheckpointError, match="camera mismatch"):
        clf.check_compatible("synthetic", {**CAMERA, "elevation": -30.0})
    with pytest.raises(CheckpointError, match="camera mismatch"):
        clf.check_compatible("synthetic", None)
    rev = clf.metadata["task_revision"]
    clf.check_compatible("synthetic", dict(CAMERA), rev)
    with pytest.raises(CheckpointError, match=f"revision {rev} of task 'synthetic', which is "
                                              f"now at revision {rev + 1}"):
        clf.check_compatible("synthetic", dict(CAMERA), rev + 1)


def test_save_to_missing_folder(tiny_tcnn: Trained, tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="does not exist"):
        tiny_tcnn[0].save(tmp_path / "no" / "such.pt")


def test_classifier_pickles_and_predicts_the_same(tiny_tcnn):
    import pickle

    clf, _ = tiny_tcnn
    frames = np.zeros((2, 160, 160, 3), dtype=np.uint8)
    before = clf.predict(frames)
    copy = pickle.loads(pickle.dumps(clf))
    np.testing.assert_array_equal(copy.predict(frames), before)


def test_warm_up_builds_the_engine_before_first_use(saved: Path, test_ds: DemoDataset) -> None:
    clf = SuccessClassifier.load(saved, engine="torch")
    assert clf._engine is None
    assert clf.warm_up() is clf and clf._engine is not None
    frames = test_ds.frame_set().frames[:3]
    np.testing.assert_array_equal(clf.predict(frames),
                                  SuccessClassifier.load(saved, engine="torch").predict(frames))
