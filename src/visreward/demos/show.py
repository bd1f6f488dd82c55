"""A PNG contact sheet of demonstration frames with their labels, for a person to check."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from visreward.demos.dataset import DemoDataset
from visreward.io import atomic_path

_GREEN = (40, 200, 60)
_RED = (220, 40, 40)


def contact_sheet(
    ds: DemoDataset, max_episodes: int = 8, frames_per_episode: int = 10, border: int = 4
) -> np.ndarray:
    """(H', W', 3) uint8 image: one row per episode, frames evenly spaced in time.

    Each frame gets a green border when labelled success, red otherwise, and a caption
    with the step, the label and the progress target.
    """
    from PIL import Image, ImageDraw

    episodes = ds.episodes[:max_episodes]
    h, w, _ = ds.image_shape
    cell_h, cell_w = h + 2 * border + 12, w + 2 * border
    sheet = Image.new("RGB", (cell_w * frames_per_episode, cell_h * len(episodes)), (255,) * 3)
    draw = ImageDraw.Draw(sheet)
    for r, ep in enumerate(episodes):
        idx = np.linspace(0, len(ep) - 1, frames_per_episode).round().astype(int)
        for c, t in enumerate(idx):
            x0, y0 = c * cell_w, r * cell_h
            colour = _GREEN if ep.success[t] else _RED
            draw.rectangle([x0, y0, x0 + cell_w - 1, y0 + h + 2 * border - 1], fill=colour)
            sheet.paste(Image.fromarray(ep.frames[t]), (x0 + border, y0 + border))
            label = "S" if ep.success[t] else "F"
            draw.text(
                (x0 + 2, y0 + h + 2 * border),
                f"{ep.kind[0]}{r} t={t} {label} p={ep.progress[t]:.2f}",
                fill=(0, 0, 0),
            )
    return np.asarray(sheet)


def write_contact_sheet(ds: DemoDataset, path: str | os.PathLike[str], **kwargs: int) -> Path:
    """Write :func:`contact_sheet` as a PNG, atomically."""
    from PIL import Image

    path = Path(path)
    with atomic_path(path) as tmp:
        Image.fromarray(contact_sheet(ds, **kwargs)).save(tmp, format="PNG")
    return path
