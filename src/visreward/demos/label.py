"""The labelling page: one self-contained HTML file to mark each episode's first success.

``visreward demos label DATASET [--out PAGE.html] [--classifier C]`` writes the page. It
needs no server and no network: the frames are embedded as base64 JPEG thumbnails, the
code inline (``label_page.html`` beside this module). Per episode it shows a large view of
the current frame, a range slider and a strip of every frame, coloured by its label; the
user marks the first success frame (or "never", or toggles single frames) and saves a
labels file (:mod:`visreward.demos.labels`) as a download. With a classifier, P(success)
of each frame is drawn under the strip, and each episode opens with the classifier's
suggested first success frame (:func:`suggest_first_success`) selected.
"""

from __future__ import annotations

import base64
import io
import json
import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from visreward.demos.dataset import DemoDataset
from visreward.demos.labels import LABELS_FORMAT, LABELS_VERSION
from visreward.io import write_text_atomic


class FrameScorer(Protocol):
    """What the page needs of a success classifier (a
    :class:`visreward.classifiers.SuccessClassifier` is one): P(success) per frame, its
    decision threshold, and a check that it was trained for the dataset's task and camera."""

    @property
    def threshold(self) -> float: ...

    def predict(self, frames: Any) -> np.ndarray: ...

    def check_compatible(self, task_name: str, camera: Mapping[str, Any] | None,
                         revision: int | None = None) -> None: ...


_PLACEHOLDER = "__VISREWARD_DATA__"
JPEG_QUALITY = 90


def suggest_first_success(prob: np.ndarray, threshold: float) -> int | None:
    """The first success frame whose step labelling (failure before it, success from it on)
    disagrees with the fewest of the classifier's decisions ``prob >= threshold``; ``None``
    when "never succeeds" fits best. Ties go to the earliest frame.

    >>> suggest_first_success(np.array([0.1, 0.7, 0.2, 0.1, 0.9, 0.8, 0.9]), 0.5)
    4
    >>> suggest_first_success(np.array([0.1, 0.2, 0.9]), 0.95) is None
    True
    """
    d = np.asarray(prob, dtype=np.float64) >= threshold
    n = len(d)
    pos_before = np.concatenate([[0], np.cumsum(d)])  # successes among frames [0, k)
    neg_from = (n - np.arange(n + 1)) - (pos_before[-1] - pos_before)  # failures in [k, n)
    k = int(np.argmin(pos_before + neg_from))
    return None if k == n else k


def _data_uri(frame: np.ndarray) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(frame).save(buf, format="JPEG", quality=JPEG_QUALITY)
    return "data:image/jpeg;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def page_data(ds: DemoDataset, classifier: FrameScorer | None = None, *,
              dataset_name: str = "dataset", classifier_name: str = "classifier"
              ) -> dict[str, Any]:
    """What the page embeds: per episode its name, frames (data URIs), stored labels and,
    with a classifier (checked against the dataset's task and camera), P per frame and the
    suggested first success frame."""
    if classifier is not None:
        classifier.check_compatible(ds.task_name, ds.camera, int(ds.task.get("revision", 1)))
    episodes = []
    for name, e in zip(ds.episode_names, ds.episodes, strict=True):
        entry: dict[str, Any] = {
            "name": name,
            "frames": [_data_uri(f) for f in e.frames],
            "labels": [int(v) for v in np.asarray(e.success, dtype=bool)],
            "prob": None,
            "suggested": None,
        }
        if classifier is not None:
            prob = classifier.predict(e.frames)
            entry["prob"] = [round(float(p), 4) for p in prob]
            entry["suggested"] = suggest_first_success(prob, classifier.threshold)
        episodes.append(entry)
    stem = Path(dataset_name).stem
    return {
        "format": LABELS_FORMAT,
        "version": LABELS_VERSION,
        "dataset": dataset_name,
        "task": ds.task_name,
        "labelled": ds.labelled,
        "classifier": None if classifier is None else classifier_name,
        "threshold": None if classifier is None else classifier.threshold,
        "labels_file": f"{stem}-labels.json",
        "episodes": episodes,
    }


def render_page(data: dict[str, Any]) -> str:
    """The page's HTML with ``data`` embedded (as JSON that cannot close its script tag)."""
    template = resources.files("visreward.demos").joinpath("label_page.html").read_text()
    payload = json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")
    return template.replace(_PLACEHOLDER, payload, 1)


def write_label_page(ds: DemoDataset, path: str | os.PathLike[str],
                     classifier: FrameScorer | None = None, *,
                     dataset_name: str = "dataset", classifier_name: str = "classifier"
                     ) -> Path:
    """Write the labelling page of ``ds`` to ``path`` atomically; returns the path."""
    path = Path(path)
    data = page_data(ds, classifier, dataset_name=dataset_name,
                     classifier_name=classifier_name)
    write_text_atomic(path, render_page(data))
    return path
