"""A user's recordings, made in the test: a coloured square moving left to right, red before
the episode's first success frame and green from it on (videos through PyAV, frames as
PNG/JPEG through Pillow)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

SQUARE = 24


def square_frames(n: int, width: int = 160, height: int = 160,
                  first_success: int | None = None) -> np.ndarray:
    """(n, height, width, 3) uint8: a dark background and a moving square."""
    frames = np.full((n, height, width, 3), 30, dtype=np.uint8)
    y = (height - SQUARE) // 2
    for t in range(n):
        x = round(t * (width - SQUARE) / max(n - 1, 1))
        ok = first_success is not None and t >= first_success
        frames[t, y:y + SQUARE, x:x + SQUARE] = (40, 220, 60) if ok else (230, 40, 40)
    return frames


def write_video(path: Path, frames: np.ndarray, fps: int = 10) -> Path:
    import av

    with av.open(str(path), "w") as out:
        stream = out.add_stream("libx264", rate=fps)
        stream.width, stream.height = frames.shape[2], frames.shape[1]
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "10"}
        for f in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(f, format="rgb24")):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path


def write_frame_folder(folder: Path, frames: np.ndarray, suffix: str = ".png") -> Path:
    """Frames as ``f0.png, f1.png, ... f11.png`` (not zero-padded: natural order matters)."""
    from PIL import Image

    folder.mkdir(parents=True)
    for t, f in enumerate(frames):
        Image.fromarray(f).save(folder / f"f{t}{suffix}", quality=95)
    return folder


def write_labels(path: Path, episodes: dict[str, Any], **extra: Any) -> Path:
    doc = {"format": "visreward-labels", "version": 1, "episodes": episodes, **extra}
    path.write_text(json.dumps(doc))
    return path
