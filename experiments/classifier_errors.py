"""Where does a success classifier err? Every wrong frame of a test dataset, with its
oracle measure and the classifier's P(success) (threshold 0.5, as Table 2 scores it).

    .venv/bin/python experiments/classifier_errors.py CHECKPOINT.pt TEST.h5
"""

from __future__ import annotations

import argparse

import numpy as np

from visreward.classifiers import SuccessClassifier
from visreward.demos.dataset import load_dataset


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("checkpoint")
    p.add_argument("test")
    args = p.parse_args()
    clf = SuccessClassifier.load(args.checkpoint)
    ds = load_dataset(args.test)
    frames = np.concatenate([e.frames for e in ds.episodes])
    measures = np.concatenate([e.measures for e in ds.episodes])
    labels = np.concatenate([e.success for e in ds.episodes])
    prob = np.concatenate([clf.predict(frames[i:i + 256]) for i in range(0, len(frames), 256)])
    wrong = np.flatnonzero(labels != (prob >= 0.5))
    print(f"{len(wrong)} errors in {len(frames)} frames "
          f"({int((~labels[wrong]).sum())} false positives)")
    for i in wrong:
        kind = "false positive" if not labels[i] else "false negative"
        print(f"  frame {i}: {kind}, measure {measures[i]:.4f}, P {prob[i]:.2f}")


if __name__ == "__main__":
    main()
