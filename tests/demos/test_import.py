"""`visreward demos import`: a user's videos or frame folders -> a recorded dataset that
trains and scores a classifier; every bad input gets one clear error naming file and frame."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from visreward.classifiers.data import synthetic_dataset
from visreward.cli import main
from visreward.demos.dataset import DemoDataset, Episode, load_dataset, save_dataset
from visreward.demos.importer import fit_frame, import_recordings
from visreward.errors import ConfigError, DatasetError

from .recordings import square_frames, write_frame_folder, write_labels, write_video

N, A_FIRST, B_FIRST = 12, 6, 4
B_LABELS = [0] * B_FIRST + [1] * (N - B_FIRST)


@pytest.fixture(scope="module")
def videos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """a.mp4 at 160x160, b.mp4 at 200x150 (needs --fit)."""
    d = tmp_path_factory.mktemp("videos")
    write_video(d / "a.mp4", square_frames(N, first_success=A_FIRST))
    write_video(d / "b.mp4", square_frames(N, 200, 150, first_success=B_FIRST))
    return d


@pytest.fixture(scope="module")
def labels(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_labels(tmp_path_factory.mktemp("labels") / "labels.json",
                        {"a": {"first_success": A_FIRST}, "b": {"labels": B_LABELS}})


def _fails(argv: list[str], capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("visreward: error: ") and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, err
    return err


def _import(src: Path, labels: Path | None, out: Path, *extra: str) -> list[str]:
    argv = ["demos", "import", str(src), "--task", "my-robot", "--out", str(out), *extra]
    return argv + (["--labels", str(labels)] if labels is not None else [])


def test_import_videos(videos: Path, labels: Path, tmp_path: Path,
                       capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "robot.h5"
    # b.mp4 is 200x150: refused unless --fit says how to make it 160x160
    _fails(_import(videos, labels, out), capsys, "b.mp4", "frame 0", "200x150", "--fit resize")
    assert not out.exists()
    assert main(_import(videos, labels, out, "--fit", "resize")) == 0
    assert "2 recorded episodes, 24 frames (14 labelled success)" in capsys.readouterr().out
    ds = load_dataset(out)
    assert ds.recorded and ds.labelled and ds.camera is None and ds.task_name == "my-robot"
    assert ds.task["source"] == "recorded" and ds.config["fit"] == "resize"
    assert ds.episode_names == ["a", "b"]
    for e in ds.episodes:
        assert e.kind == "recorded" and e.frames.shape == (N, 160, 160, 3)
        assert all(getattr(e, a) is None for a in ("measures", "states", "actions", "dense",
                                                   "sparse"))
        np.testing.assert_allclose(e.progress, np.arange(N) / (N - 1), rtol=1e-6)
    a, b = ds.episodes
    np.testing.assert_array_equal(a.success, np.arange(N) >= A_FIRST)
    np.testing.assert_array_equal(b.success, np.asarray(B_LABELS, dtype=bool))
    assert (a.episode_success, a.episode_length) == (True, A_FIRST + 1)
    # decoded in RGB order, close to what was encoded (H.264 is lossy)
    want = square_frames(N, first_success=A_FIRST).astype(int)
    assert np.abs(a.frames.astype(int) - want).mean() < 3
    with h5py.File(out) as f:  # version 2: the oracle arrays are absent, not zero-filled
        assert f.attrs["format_version"] == 2 and "measures" not in f["data/demo_0"]
        assert f["data/demo_1"].attrs["name"] == "b"


def test_fit_modes() -> None:
    frame = np.zeros((150, 200, 3), dtype=np.uint8)
    frame[:, :25] = (0, 0, 255)  # blue left edge, outside the centred 150 x 150 square
    frame[:, 25:175] = (255, 0, 0)
    resized = fit_frame(frame, "resize", "x")
    cropped = fit_frame(frame, "center-crop", "x")
    assert resized.shape == cropped.shape == (160, 160, 3)
    assert resized[:, :10, 2].mean() > 200  # the whole frame, squeezed
    assert cropped[:, :, 2].max() < 10 and cropped[:, :, 0].min() > 245  # the centre only
    same = np.zeros((160, 160, 3), dtype=np.uint8)
    assert fit_frame(same, "error", "x") is same
    with pytest.raises(DatasetError, match=r"frame 3 is 200x150 \(width x height\)"):
        fit_frame(frame, "error", "frame 3")


def test_import_frame_folders(tmp_path: Path) -> None:
    src = tmp_path / "src"
    want = square_frames(N, first_success=3)
    write_frame_folder(src / "pick-1", want)  # f0.png ... f11.png: natural order
    write_frame_folder(src / "pick-2", square_frames(N), suffix=".jpg")
    (src / ".DS_Store").write_text("hidden entries are ignored")
    lab = write_labels(tmp_path / "l.json", {"pick-1": {"first_success": 3},
                                             "pick-2": {"first_success": None}})
    ds = import_recordings(src, "my-robot", lab)
    assert ds.episode_names == ["pick-1", "pick-2"]
    np.testing.assert_array_equal(ds.episodes[0].frames, want)  # PNG: exact, f10 after f9
    np.testing.assert_array_equal(ds.episodes[0].success, np.arange(N) >= 3)
    assert not ds.episodes[1].success.any() and not ds.episodes[1].episode_success
    assert np.abs(ds.episodes[1].frames.astype(int) - square_frames(N)).mean() < 3


def test_recorded_dataset_trains_and_scores_a_classifier(
        videos: Path, labels: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = tmp_path / "robot.h5"
    assert main(_import(videos, labels, data, "--fit", "center-crop")) == 0
    out = tmp_path / "robot-fast.pt"
    # "my-robot" is no registered task: a recorded dataset names its own
    assert main(["classifier", "train", "--task", "my-robot", "--arch", "fast", "--train",
                 str(data), "--test", str(data), "--out", str(out), "epochs=1",
                 "progress_bar=false", "num_threads=1"]) == 0
    assert "| my-robot |" in out.with_suffix(".md").read_text()
    capsys.readouterr()
    assert main(["classifier", "evaluate", str(out), "--demos", str(data)]) == 0
    scores = json.loads(capsys.readouterr().out)
    assert scores["task"] == "my-robot" and 0 <= scores["accuracy"] <= 1
    _fails(["classifier", "train", "--task", "other", "--arch", "fast", "--train", str(data),
            "--test", str(data), "--out", str(tmp_path / "o.pt")], capsys,
           "of task 'my-robot', not 'other'")


def test_unlabelled_import_is_refused_for_training(
        videos: Path, labels: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = tmp_path / "raw.h5"
    assert main(_import(videos, None, data, "--fit", "resize")) == 0
    assert "(unlabelled)" in capsys.readouterr().out
    ds = load_dataset(data)
    assert not ds.labelled and not any(e.success.any() for e in ds.episodes)
    with pytest.raises(DatasetError, match="no success labels yet"):
        ds.frame_set()
    _fails(["classifier", "train", "--task", "my-robot", "--arch", "fast", "--train",
            str(data), "--test", str(data), "--out", str(tmp_path / "m.pt")], capsys,
           "no success labels yet", "demos relabel")
    assert main(["demos", "relabel", str(data), str(labels)]) == 0  # labelled from now on
    relabelled = load_dataset(tmp_path / "raw-relabelled.h5")
    assert relabelled.labelled and len(relabelled.frame_set()) == 2 * N


# -- bad input: one clear error each ------------------------------------------------------
@pytest.mark.parametrize("episodes, needles", [
    ({"a": {"first_success": 1}, "b": {"labels": B_LABELS}, "c": {"first_success": 2}},
     ["labels for episode(s) 'c'", "does not hold", "it holds 'a', 'b'"]),
    ({"a": {"first_success": 1}}, ["no labels for episode(s) 'b'", "b.mp4"]),
    ({"a": {"first_success": N}, "b": {"labels": B_LABELS}},
     ["episode 'a'", "a.mp4", f"first_success {N} is past the last frame ({N - 1}"]),
    ({"a": {"first_success": 1}, "b": {"labels": B_LABELS[:-1]}},
     ["episode 'b'", f"{N - 1} per-frame labels for {N} frames"]),
    ({"a": {"first_success": -1}, "b": {"labels": B_LABELS}}, ["first_success must be"]),
    ({"a": {"first_success": True}, "b": {"labels": B_LABELS}}, ["first_success must be"]),
    ({"a": {"first": 1}, "b": {"labels": B_LABELS}}, ["episode 'a' needs"]),
    ({"a": {"first_success": 1}, "b": {"labels": [0, 2, *B_LABELS[2:]]}},
     ["label of frame 1 must be 0 or 1"]),
])
def test_bad_labels(videos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                    episodes: dict[str, object], needles: list[str]) -> None:
    lab = write_labels(tmp_path / "bad.json", episodes)
    out = tmp_path / "o.h5"
    _fails(_import(videos, lab, out, "--fit", "resize"), capsys, "bad.json", *needles)
    assert not out.exists()


def test_bad_labels_files(videos: Path, tmp_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o.h5"
    cases = {
        "{not json": "not readable JSON",
        json.dumps({"format": "other", "version": 1, "episodes": {}}): "not a visreward labels",
        json.dumps({"format": "visreward-labels", "version": 2, "episodes": {"a": {}}}):
            "labels version 2",
        json.dumps({"format": "visreward-labels", "version": 1, "episodes": {},
                    "extra": 1}): "unknown keys ['extra']",
        json.dumps({"format": "visreward-labels", "version": 1, "episodes": []}):
            "'episodes' must be a non-empty object",
    }
    for text, needle in cases.items():
        (tmp_path / "l.json").write_text(text)
        _fails(_import(videos, tmp_path / "l.json", out), capsys, "l.json", needle)
    _fails(_import(videos, tmp_path / "none.json", out), capsys, "none.json", "does not exist")
    assert not out.exists()


def test_bad_recordings(videos: Path, labels: Path, tmp_path: Path,
                        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o.h5"

    def fails(src: Path, *needles: str) -> None:
        _fails(_import(src, None, out, "--fit", "resize"), capsys, *needles)
        assert not out.exists()

    fails(tmp_path / "missing", "does not exist")
    (tmp_path / "empty").mkdir()
    fails(tmp_path / "empty", "'" + str(tmp_path / "empty") + "' is empty")
    bad = tmp_path / "bad"
    bad.mkdir()
    write_video(bad / "a.mp4", square_frames(4))
    (bad / "c.mp4").write_bytes(b"this is no video" * 10)
    fails(bad, "c.mp4", "not readable")
    (bad / "c.mp4").unlink()
    (bad / "notes.txt").write_text("x")
    fails(bad, "notes.txt", "neither a video")
    (bad / "notes.txt").unlink()
    write_frame_folder(bad / "frames", square_frames(2))
    fails(bad, "mixes videos and frame folders")

    mixed = tmp_path / "mixed"
    write_frame_folder(mixed / "ep", square_frames(3))
    write_frame_folder(mixed / "ep2", square_frames(2))
    from PIL import Image

    Image.fromarray(square_frames(1, 120, 120)[0]).save(mixed / "ep" / "f3.png")
    fails(mixed, "f3.png", "120x120", "frames of mixed sizes")
    (mixed / "ep" / "f3.png").write_bytes(b"no png")
    fails(mixed, "f3.png", "not a readable image")
    (mixed / "ep" / "f3.png").unlink()
    (mixed / "ep" / "f3.bmp").write_bytes(b"")
    fails(mixed, "f3.bmp", "not a PNG or JPEG frame")
    (mixed / "ep" / "f3.bmp").unlink()
    (mixed / "ep3").mkdir()
    fails(mixed, "ep3", "holds no frames")
    _fails(["demos", "import", str(videos), "--task", "my robot", "--out", str(out)], capsys,
           "task name 'my robot'")


# -- the format: recorded episodes in version 2, version 1 files still read ----------------
def test_format_versions(tmp_path: Path) -> None:
    sim = synthetic_dataset(2, 4, seed=0)
    path = save_dataset(sim, tmp_path / "sim.h5")
    with h5py.File(path, "r+") as f:  # a simulator dataset is still a version 1 file
        assert f.attrs["format_version"] == 1
        del f.attrs["labelled"]  # as written before version 2
    back = load_dataset(path)
    assert back.labelled and not back.recorded and back.episode_names == ["demo_0", "demo_1"]
    assert back.fingerprint() == sim.fingerprint()
    with h5py.File(path, "r+") as f:
        del f["data/demo_1/measures"]
    with pytest.raises(DatasetError, match=r"sim\.h5.*damaged or incomplete"):
        load_dataset(path)
    with h5py.File(path, "r+") as f:
        f.attrs["format_version"] = 2
    with pytest.raises(DatasetError, match=r"sim\.h5.*'expert' episode needs 'measures'"):
        load_dataset(path)

    frames = np.zeros((3, 160, 160, 3), np.uint8)
    rec = Episode(frames=frames, success=np.zeros(3, bool), progress=np.zeros(3, np.float32),
                  kind="recorded", name="r")
    with pytest.raises(DatasetError, match="only recorded episodes may lack"):
        Episode(frames=frames, success=np.zeros(3, bool), progress=np.zeros(3, np.float32))
    with pytest.raises(DatasetError, match="recorded episodes only"):
        DemoDataset(episodes=(rec, sim.episodes[0]), task={"name": "x"}, seed=0)
    with pytest.raises(DatasetError, match="names must be unique"):
        DemoDataset(episodes=(rec, rec), task={"name": "x", "source": "recorded"}, seed=-1)
    with pytest.raises(ConfigError, match="fit must be one of"):
        import_recordings(tmp_path, "x", None, fit="stretch")
