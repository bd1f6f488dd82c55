"""Demonstrations: collection from scripted experts and the on-disk HDF5 format."""

from visreward.demos.dataset import (
    FORMAT_NAME,
    FORMAT_VERSION,
    DemoDataset,
    Episode,
    FrameSet,
    load_dataset,
    save_dataset,
)

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "DemoDataset",
    "Episode",
    "FrameSet",
    "load_dataset",
    "save_dataset",
]
