"""Shared test helpers: tiny architectures, fast training settings, synthetic datasets."""

from __future__ import annotations

from visreward.classifiers import ArchConfig
from visreward.classifiers.data import synthetic_dataset
from visreward.demos.dataset import DemoDataset

SIZE = 160
CAMERA = {"distance": 1.0, "azimuth": 90.0, "elevation": -45.0, "lookat": [0.0, 0.0, 0.0],
          "name": "synthetic", "width": SIZE, "height": SIZE}
TINY_CNN = ArchConfig(kind="cnn", widths=(4, 8, 8, 8, 8, 8), head_width=8)
TINY_TCNN = ArchConfig(kind="tcnn", widths=(4, 8, 8, 8), pathway_widths=(8, 8), head_width=8,
                      stem_stride=2)
TINY_FAST = ArchConfig(kind="cnn", widths=(4, 8, 8, 8, 8), head_width=8, stem_stride=4,
                       progress_head=True)
FAST_TRAIN = dict(epochs=6, batch_size=16, lr=5e-3, patience=0, progress_bar=False,
                  num_threads=1)  # one thread: robust on a busy 2-core machine


def make_dataset(n_episodes: int, seed: int, task: str = "synthetic",
                 length: int = 16) -> DemoDataset:
    """Dark noisy frames; from a random step on, a bright 24 px square (success)."""
    return synthetic_dataset(n_episodes, length, seed=seed, task=task, camera=dict(CAMERA))
