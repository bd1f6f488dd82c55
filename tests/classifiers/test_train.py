"""Training: learns a synthetic task, splits by episode, is deterministic, respects limits."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from visreward.classifiers import (
    SuccessClassifier,
    TrainHistory,
    evaluate_classifier,
    split_by_episode,
    train_classifier,
)
from visreward.demos.dataset import DemoDataset
from visreward.errors import ConfigError, DatasetError

from .helpers import FAST_TRAIN, TINY_FAST, TINY_TCNN, make_dataset


def test_tcnn_learns_bright_square(tiny_tcnn: tuple[SuccessClassifier, TrainHistory],
                                   train_ds: DemoDataset, test_ds: DemoDataset) -> None:
    clf, history = tiny_tcnn
    m = evaluate_classifier(clf, test_ds)
    assert m["accuracy"] > 0.85 and m["roc_auc"] > 0.9, m
    assert m["progress_mae"] < 0.3
    # the returned weights are those of the recorded best epoch: their BCE on the held-out
    # episodes, recomputed here with the eval-mode model, is that epoch's val_bce, and no
    # epoch's val_bce beats it by more than min_delta
    tc = clf.metadata["train_config"]
    best = history.records[history.best_epoch - 1]
    assert history.best_epoch == tc["best_epoch"] and best["epoch"] == history.best_epoch
    assert best["val_bce"] <= min(r["val_bce"] for r in history.records) + tc["min_delta"]
    fs = train_ds.frame_set(tc["kinds"])
    val = fs.subset(np.isin(fs.episode, tc["val_episodes"]))
    assert len(val) == tc["val_frames"] > 0
    with torch.inference_mode():
        logit, _ = clf.model.eval()(torch.from_numpy(val.frames))
    bce = F.binary_cross_entropy_with_logits(logit, torch.from_numpy(val.success).float())
    assert float(bce) == pytest.approx(best["val_bce"], rel=1e-4)
    assert clf.metadata["metrics"]["val_bce"] == best["val_bce"]
    assert {"train_loss", "val_bce", "val_accuracy"} <= set(history.records[0])


def test_fast_learns_and_metadata(tiny_fast: tuple[SuccessClassifier, TrainHistory],
                                  train_ds: DemoDataset, test_ds: DemoDataset) -> None:
    clf, _ = tiny_fast
    assert evaluate_classifier(clf, test_ds)["accuracy"] > 0.8
    meta = clf.metadata
    assert meta["task"] == "synthetic" and meta["camera"] == train_ds.camera
    assert meta["data_sha256"] == train_ds.fingerprint()
    assert meta["threshold"] == 0.5 and meta["image_size"] == 160
    assert meta["train_config"]["seed"] == 0 and "val_accuracy" in meta["metrics"]
    assert meta["train_config"]["threads"] == FAST_TRAIN["num_threads"]  # the weights vary with it


def test_same_seed_same_result(train_ds: DemoDataset) -> None:
    kw = {**FAST_TRAIN, "epochs": 2}
    a, ha = train_classifier(train_ds, TINY_FAST, seed=3, **kw)
    b, hb = train_classifier(train_ds, TINY_FAST, seed=3, **kw)
    frames = train_ds.frame_set().frames[:8]
    np.testing.assert_array_equal(a.predict(frames), b.predict(frames))
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in ha.records]
    assert strip == [{k: v for k, v in r.items() if k != "seconds"} for r in hb.records]


def test_precise_bn_on_a_subset_sets_the_statistics_of_those_frames(
        train_ds: DemoDataset) -> None:
    from visreward.classifiers.train import _bn_frames, _recompute_bn_stats

    kw = {**FAST_TRAIN, "epochs": 1}
    clf, _ = train_classifier(train_ds, TINY_FAST, precise_bn_frames=16, **kw)
    assert clf.metadata["train_config"]["precise_bn_frames"] == 16
    fs = train_ds.frame_set()
    sub = _bn_frames(fs, 16, seed=0)
    assert len(sub) == 16 and len(_bn_frames(fs, 10**6, seed=0)) == len(fs)
    np.testing.assert_array_equal(sub.frames, _bn_frames(fs, 16, seed=0).frames)  # seeded
    model = clf.model
    _recompute_bn_stats(model, sub, batch_size=8)
    bn = next(m for m in model.modules() if isinstance(m, torch.nn.BatchNorm2d))
    means = []
    model.train()
    with torch.no_grad():  # the first BatchNorm's input: its running mean is their mean
        hook = bn.register_forward_hook(lambda m, i, o: means.append(i[0].mean((0, 2, 3))))
        model(torch.from_numpy(sub.frames))
        hook.remove()
    model.eval()
    torch.testing.assert_close(bn.running_mean, means[0], rtol=1e-4, atol=1e-5)
    with pytest.raises(ConfigError, match="precise_bn_frames must be an integer >= 2 or "
                                          "None, got 1"):
        train_classifier(train_ds, TINY_FAST, precise_bn_frames=1, **kw)


def test_split_holds_out_whole_episodes(train_ds: DemoDataset) -> None:
    fs = train_ds.frame_set()
    tr, va = split_by_episode(fs.episode, fs.success, 0.25, seed=0)
    assert not (tr & va).any() and (tr | va).all()
    assert not set(fs.episode[tr]) & set(fs.episode[va])
    assert len(set(fs.episode[va])) == 2
    assert fs.success[va].any() and not fs.success[va].all()


def test_augment_and_pos_weight_run(train_ds: DemoDataset) -> None:
    _, h = train_classifier(train_ds, TINY_FAST, seed=0, **{**FAST_TRAIN, "epochs": 1},
                            augment=True, pos_weight="balanced")
    assert len(h.records) == 1


def test_time_limit_stops(train_ds: DemoDataset) -> None:
    _, h = train_classifier(train_ds, TINY_FAST, **{**FAST_TRAIN, "epochs": 50},
                            max_minutes=1e-4)
    assert len(h.records) == 1 and "time limit" in h.stop_reason


def test_bad_training_options(train_ds: DemoDataset) -> None:
    with pytest.raises(ConfigError):
        train_classifier(train_ds, TINY_FAST, no_such_option=1)
    with pytest.raises(ConfigError):
        train_classifier(train_ds, TINY_FAST, pos_weight="heavy")
    with pytest.raises(ConfigError):
        train_classifier(train_ds, TINY_FAST, val_fraction=1.0, progress_bar=False)
    small = make_dataset(2, seed=5)
    odd = DemoDataset(episodes=tuple(e.__class__(**{**e.__dict__, "frames": e.frames[:, :80]})
                                     for e in small.episodes), task=small.task, seed=0)
    with pytest.raises(DatasetError, match="160"):
        train_classifier(odd, TINY_FAST)


def test_ignore_band_leaves_out_near_threshold_failures(train_ds: DemoDataset) -> None:
    """Failure frames within ignore_band x threshold of success are left out of training;
    success frames and far failures stay. Without measures it is refused."""
    import dataclasses

    thr = 0.1
    eps = []
    for e in train_ds.episodes:  # failures at 2 x threshold before success, 10 x elsewhere
        m = np.where(e.success, 0.0, 10 * thr)
        first = int(np.argmax(e.success)) if e.success.any() else len(m)
        m[max(0, first - 3):first] = 2 * thr
        eps.append(dataclasses.replace(e, measures=m))
    ds = dataclasses.replace(train_ds, episodes=tuple(eps),
                             task={**train_ds.task, "threshold": thr})
    near = sum(int(((~e.success) & (e.measures < 3 * thr)).sum()) for e in eps)
    assert near > 0
    clf, _ = train_classifier(ds, TINY_FAST, seed=0, **{**FAST_TRAIN, "epochs": 1},
                              ignore_band=3)
    cfg = clf.metadata["train_config"]
    assert cfg["ignored_frames"] == near
    assert cfg["train_frames"] + cfg["val_frames"] == sum(len(e) for e in eps) - near
    with pytest.raises(DatasetError, match="ignore_band needs"):
        train_classifier(train_ds, TINY_FAST, **{**FAST_TRAIN, "epochs": 1}, ignore_band=3)
    with pytest.raises(ConfigError, match="ignore_band must be"):
        train_classifier(ds, TINY_FAST, ignore_band=0.5)


def test_progress_target_completion_regresses_the_approach(train_ds: DemoDataset,
                                                           test_ds: DemoDataset) -> None:
    """progress_target='completion': the head learns min(t / k, 1) (k: the first success
    frame; 0 in episodes without one), it is recorded, and scoring compares the head with
    that target; an unknown target is one clear error naming the allowed ones."""
    from visreward.classifiers.data import completion_progress

    clf, _ = train_classifier(train_ds, TINY_TCNN, seed=0, **FAST_TRAIN,
                              progress_target="completion")
    assert clf.metadata["train_config"]["progress_target"] == "completion"
    fs = test_ds.frame_set()
    target = completion_progress(fs.success, fs.episode)
    assert not np.allclose(target, fs.progress)  # not the paper's clock
    pred = clf.predict_progress(fs.frames)
    mae = evaluate_classifier(clf, test_ds)["progress_mae"]
    assert mae == pytest.approx(float(np.abs(pred - target).mean()), rel=1e-5)
    assert mae < float(np.abs(pred - fs.progress).mean())  # it learned completion, not time
    with pytest.raises(ConfigError, match=r"progress_target must be one of time, completion"):
        train_classifier(train_ds, TINY_TCNN, progress_target="distance")
