"""Importing a user's own recordings (a real robot's videos or frame folders) as a dataset.

``SRC`` is either a folder of videos (one episode each: ``.mp4``, ``.avi``, ``.mov``,
``.mkv``, ``.webm``, ``.m4v``; read with PyAV) or a folder of frame folders (one episode
each: ``.png``/``.jpg``/``.jpeg`` files, in natural name order, so ``f2`` comes before
``f10``). Hidden entries (``.name``) are ignored; anything else is an error. An episode is
named by its video's file name without the suffix or by its folder's name, which is how a
labels file (:mod:`visreward.demos.labels`) refers to it.

Frames must be 160 x 160 unless ``fit`` says how to make them so:

- ``"error"`` (default): any other size is an error: never a silent resize.
- ``"resize"``: the whole frame is scaled to 160 x 160 (bilinear); a non-square frame is
  stretched.
- ``"center-crop"``: the largest centred square is cut out and scaled to 160 x 160; nothing
  is stretched, the edges of the longer side are lost.

Apply the same :func:`fit_frame` to the robot's camera frames when the classifier runs.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from visreward.demos.dataset import RECORDED, DemoDataset, Episode
from visreward.demos.labels import (
    EpisodeLabels,
    check_names,
    episode_summary,
    read_labels,
)
from visreward.errors import ConfigError, DatasetError
from visreward.io import file_sha256
from visreward.provenance import provenance
from visreward.tasks.camera import IMAGE_SIZE

FIT_MODES = ("error", "resize", "center-crop")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")
FRAME_SUFFIXES = (".png", ".jpg", ".jpeg")
_TASK_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


@dataclass(frozen=True)
class Recording:
    """One episode's source: a video file or a folder of frame files."""

    name: str
    path: Path
    is_video: bool


def _natural_key(name: str) -> list[int | str]:
    return [int(p) if p.isdigit() else p.lower() for p in re.split(r"(\d+)", name)]


def _visible(folder: Path) -> list[Path]:
    return sorted((p for p in folder.iterdir() if not p.name.startswith(".")),
                  key=lambda p: _natural_key(p.name))


def find_recordings(src: str | os.PathLike[str]) -> list[Recording]:
    """The episodes in ``src`` in name order; :class:`DatasetError` for an empty folder, a
    mix of videos and folders, or a file that is neither."""
    src = Path(src)
    if not src.is_dir():
        raise DatasetError(f"recordings folder {str(src)!r} does not exist or is not a folder")
    entries = _visible(src)
    if not entries:
        raise DatasetError(f"recordings folder {str(src)!r} is empty: give one video per "
                           f"episode or one folder of frames per episode")
    videos = [p for p in entries if p.is_file() and p.suffix.lower() in VIDEO_SUFFIXES]
    folders = [p for p in entries if p.is_dir()]
    other = [p for p in entries if p not in videos and p not in folders]
    if other:
        raise DatasetError(f"{str(other[0])!r} is neither a video ({', '.join(VIDEO_SUFFIXES)}) "
                           f"nor a folder of frames; {str(src)!r} must hold only episodes")
    if videos and folders:
        raise DatasetError(f"{str(src)!r} mixes videos and frame folders (e.g. "
                           f"{videos[0].name!r} and {folders[0].name!r}): use one kind")
    recs = [Recording(p.stem if videos else p.name, p, bool(videos)) for p in entries]
    seen: dict[str, Path] = {}
    for r in recs:
        if r.name in seen:
            raise DatasetError(f"{str(seen[r.name])!r} and {str(r.path)!r} are both episode "
                               f"{r.name!r}: rename one")
        seen[r.name] = r.path
    return recs


def fit_frame(frame: np.ndarray, fit: str, where: str) -> np.ndarray:
    """(H, W, 3) uint8 -> (160, 160, 3) uint8 by ``fit`` (see the module docstring); the
    same fitting as a task's ``render_fit`` (:func:`visreward.tasks.rendering.fit_frame`)."""
    from visreward.tasks.rendering import fit_frame as fit_render

    h, w = frame.shape[:2]
    if (h, w) != (IMAGE_SIZE, IMAGE_SIZE) and fit == "error":
        raise DatasetError(f"{where} is {w}x{h} (width x height), not {IMAGE_SIZE}x"
                           f"{IMAGE_SIZE}: pass --fit resize or --fit center-crop to convert")
    return fit_render(frame, (IMAGE_SIZE, IMAGE_SIZE), None if fit == "error" else fit)


def _video_frames(path: Path) -> Iterator[np.ndarray]:
    import av

    try:
        container = av.open(str(path))
    except (av.FFmpegError, OSError, UnicodeDecodeError) as exc:
        raise DatasetError(f"video {str(path)!r} is not readable: {exc}") from None
    with container:
        if not container.streams.video:
            raise DatasetError(f"{str(path)!r} holds no video stream")
        i = 0
        frames = container.decode(container.streams.video[0])
        while True:
            try:
                frame = next(frames)
            except StopIteration:
                return
            except (av.FFmpegError, OSError) as exc:
                raise DatasetError(f"video {str(path)!r}: frame {i} cannot be decoded: "
                                   f"{exc}") from None
            yield frame.to_ndarray(format="rgb24")
            i += 1


def _folder_frames(folder: Path) -> Iterator[tuple[Path, np.ndarray]]:
    from PIL import Image, UnidentifiedImageError

    for p in _visible(folder):
        if not (p.is_file() and p.suffix.lower() in FRAME_SUFFIXES):
            raise DatasetError(f"{str(p)!r} is not a PNG or JPEG frame "
                               f"({', '.join(FRAME_SUFFIXES)}); a frame folder holds only frames")
        try:
            with Image.open(p) as img:
                yield p, np.asarray(img.convert("RGB"), dtype=np.uint8)
        except (UnidentifiedImageError, OSError) as exc:
            raise DatasetError(f"frame {str(p)!r} is not a readable image: {exc}") from None


def read_recording(rec: Recording, fit: str = "error") -> np.ndarray:
    """All frames of one episode, fitted: (T, 160, 160, 3) uint8.

    Raises:
        DatasetError: unreadable file, no frames, or frames of mixed sizes (naming the file
            and frame).
    """
    if fit not in FIT_MODES:
        raise ConfigError(f"fit must be one of {FIT_MODES}, got {fit!r}")
    if rec.is_video:
        source = ((f"video {str(rec.path)!r} frame {i}", f) for i, f in
                  enumerate(_video_frames(rec.path)))
    else:
        source = ((f"frame {str(p)!r}", f) for p, f in _folder_frames(rec.path))
    frames, size = [], None
    for where, frame in source:
        if size is None:
            size = frame.shape
        elif frame.shape != size:
            raise DatasetError(f"{where} is {frame.shape[1]}x{frame.shape[0]}, the episode's "
                               f"first frame {size[1]}x{size[0]}: frames of mixed sizes")
        frames.append(fit_frame(frame, fit, where))
    if not frames:
        what = "video" if rec.is_video else "frame folder"
        raise DatasetError(f"{what} {str(rec.path)!r} holds no frames")
    return np.stack(frames)


def check_task_name(name: str) -> str:
    if not _TASK_NAME.fullmatch(name):
        raise ConfigError(f"task name {name!r} must be letters, digits, '.', '_' or '-', "
                          f"starting with a letter or digit")
    return name


def recorded_task(name: str) -> dict[str, object]:
    """The ``task`` metadata of a recorded dataset: named by the user, no camera."""
    return {"name": check_task_name(name), "source": RECORDED, "camera": None, "revision": 1,
            "image_size": IMAGE_SIZE}


def import_recordings(src: str | os.PathLike[str], task: str,
                      labels: str | os.PathLike[str] | None, fit: str = "error") -> DemoDataset:
    """Read every episode of ``src`` into a recorded :class:`DemoDataset`.

    Args:
        src: the recordings folder (module docstring).
        task: the task's name (your robot's task; need not be a registered task).
        labels: a labels file naming every episode (:mod:`visreward.demos.labels`), or
            ``None``: an unlabelled dataset, to label with ``visreward demos label``.
        fit: "error", "resize" or "center-crop".

    Progress is t / (T - 1); there is no oracle (measures, states, actions, rewards absent).
    """
    if fit not in FIT_MODES:
        raise ConfigError(f"fit must be one of {FIT_MODES}, got {fit!r}")
    meta = recorded_task(task)
    recs = find_recordings(src)
    parsed: Mapping[str, EpisodeLabels] | None = None
    if labels is not None:  # check the names before decoding anything
        parsed = read_labels(labels)
        check_names(parsed, {r.name: str(r.path) for r in recs}, str(labels), str(src))
    episodes = []
    for r in recs:
        frames = read_recording(r, fit)
        t = len(frames)
        if parsed is None:
            success = np.zeros(t, dtype=bool)
        else:
            success = parsed[r.name].success(t, f"{labels}: episode {r.name!r} ({r.path})")
        ok, length = episode_summary(success)
        episodes.append(Episode(
            frames=frames, success=success,
            progress=(np.arange(t, dtype=np.float32) / max(t - 1, 1)).astype(np.float32),
            kind=RECORDED, name=r.name, episode_success=ok, episode_length=length))
    config = {
        "source": str(src), "fit": fit,
        "episodes": {r.name: r.path.name for r in recs},
        "labels": None if labels is None else {"file": Path(labels).name,
                                               "sha256": file_sha256(labels), "by": "person"},
    }
    return DemoDataset(episodes=tuple(episodes), task=meta, seed=-1, created_by=provenance(),
                       config=config, labelled=labels is not None)
