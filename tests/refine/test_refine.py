"""Refinement during RL (visreward.refine): real demos, a real tiny classifier, real SB3."""

import csv
import json
import pickle

import numpy as np
import pytest

from visreward.agents import RunSpec
from visreward.agents.evaluate import evaluate_run
from visreward.agents.train import train_run
from visreward.classifiers import ArchConfig, SuccessClassifier, train_classifier
from visreward.cli import main
from visreward.demos.collect import collect
from visreward.demos.dataset import save_dataset
from visreward.errors import ConfigError, UnknownNameError
from visreward.refine import OnlineClassifier
from visreward.refine.callback import REFINE_FIELDS, STATE_FILE, DemoEmbeddings
from visreward.tasks import get_task

from ..agents.test_agents import TINY

TINY_ARCH = ArchConfig(kind="tcnn", widths=(4, 8), pathway_widths=(8,), head_width=8)


@pytest.fixture(scope="module")
def demo_clf(tmp_path_factory):
    """(demos path, classifier path): 2 expert + 1 random Pendulum episodes, a tiny T-CNN."""
    folder = tmp_path_factory.mktemp("refine")
    ds = collect(get_task("pendulum"), 2, seed=0, random_episodes=1, progress=False)
    demos = save_dataset(ds, folder / "train.h5")
    clf, _ = train_classifier(ds, TINY_ARCH, seed=0, epochs=1, progress_bar=False)
    clf.metadata["train_data"] = str(demos)
    path = folder / "pendulum-tiny.pt"
    clf.save(path)
    return str(demos), str(path)


def spec(clf, mode, steps=600, algo="td3", **kw):
    return RunSpec(task="pendulum", algo=algo, reward="visual-dense", seed=0, steps=steps,
                   classifier=clf, overrides=TINY[algo], eval_every=200, eval_episodes=1,
                   checkpoint_every=200, refine=mode, refine_every=200, **kw)


def test_embedding_path_matches_the_classifier_and_a_round_changes_it(demo_clf):
    """The refinable copy scores like the original (ONNX with the trunk output); stored
    embeddings give the same P; fitting the tail changes P and leaves the original alone."""
    demos, path = demo_clf
    clf = SuccessClassifier.load(path)
    ref = OnlineClassifier(clf)
    from visreward.demos.dataset import load_dataset

    fs = load_dataset(demos).frame_set()
    frames = fs.frames[::7]
    p0 = clf.predict(frames)
    np.testing.assert_allclose(ref.predict(frames), p0, atol=1e-5)
    emb = ref.embed(frames)
    np.testing.assert_allclose(ref.heads_from_embedding(emb), p0, atol=5e-3)  # float16 store
    d = DemoEmbeddings.of(ref, fs.frames, fs.success)
    loss = ref.fit_tail(d.pos, d.neg, np.random.default_rng(0), neg_extra=emb)
    assert np.isfinite(loss)
    p1 = ref.predict(frames)
    assert np.abs(p1 - p0).max() > 1e-3
    np.testing.assert_allclose(clf.predict(frames), p0, atol=1e-6)  # the caller's is untouched


def test_a_progress_refinement_trains_the_progress_head_toward_its_targets(demo_clf):
    """With ``head="progress"`` a round fits the progress head: visited frames (VICE
    negatives) are pulled toward 0 and the demonstrations toward their own targets."""
    demos, path = demo_clf
    clf = SuccessClassifier.load(path)
    from visreward.demos.dataset import load_dataset

    fs = load_dataset(demos).frame_set()
    ref = OnlineClassifier(clf, head="progress")
    d = DemoEmbeddings.of(ref, fs.frames, fs.success, fs.progress)
    assert len(d.pos_target) == len(d.pos) and len(d.neg_target) == len(d.neg)
    visited = ref.embed(fs.frames[~fs.success][::3])
    before = ref.outputs_from_embedding(visited)["progress"]
    np.testing.assert_allclose(before, clf.predict_progress(fs.frames[~fs.success][::3]),
                               atol=5e-3)
    with pytest.raises(ValueError, match="one progress target per demonstration frame"):
        ref.fit_tail(d.pos, d.neg, np.random.default_rng(0), neg_extra=visited)
    for _ in range(4):
        ref.fit_tail(d.pos, d.neg, np.random.default_rng(0), neg_extra=visited,
                     pos_target=d.pos_target, neg_target=d.neg_target)
    after = ref.outputs_from_embedding(visited)["progress"]
    assert np.abs(after).mean() < np.abs(before).mean()  # toward 0, the negatives' target
    # the success refinement leaves the progress layer alone; the progress one trains it
    names = {id(p) for p in clf.model.progress.parameters()}
    assert not names & {id(p) for p in OnlineClassifier(clf).tail}
    from visreward.classifiers.models import build_model

    cnn = ArchConfig(kind="cnn", widths=(4, 8), head_width=8)
    no_head = SuccessClassifier(build_model(cnn), {**clf.metadata, "arch_config": cnn.to_dict()})
    with pytest.raises(ValueError, match="no progress head"):
        OnlineClassifier(no_head, head="progress")


def test_visual_progress_vice_run_relabels_with_the_progress_head(tmp_path, demo_clf):
    """A ``visual-progress`` run refines the head it reads: its buffer holds the final
    version's progress rewards, and health.csv grades the head against the oracle."""
    _, clf = demo_clf
    run = tmp_path / "run"
    s = RunSpec.from_dict({**spec(clf, "vice").to_dict(), "reward": "visual-progress"})
    res = train_run(s, run)
    assert res["refine"]["refine_rounds"] == 3
    rows = _health(run)
    assert {"mean_progress", "progress_rho"} <= set(rows[0])
    assert all(-1 <= float(r["progress_rho"]) <= 1 for r in rows)
    ckpt = run / "checkpoints" / "step-000000600"
    with (ckpt / "replay_buffer.pkl").open("rb") as f:
        rb = pickle.load(f)
    with np.load(ckpt / STATE_FILE) as z:
        store = z["store"]
    final = OnlineClassifier(SuccessClassifier.load(run / "classifier.pt"), head="progress")
    prog = final.outputs_from_embedding(store.reshape(-1, *store.shape[2:]))["progress"]
    np.testing.assert_allclose(rb.rewards[: rb.pos].reshape(-1), np.clip(prog, 0, 1) - 1,
                               atol=2e-2)
    first = OnlineClassifier(SuccessClassifier.load(clf), head="progress")
    old = first.outputs_from_embedding(store.reshape(-1, *store.shape[2:]))["progress"]
    assert np.abs(np.clip(old, 0, 1) - np.clip(prog, 0, 1)).max() > 1e-2


def _health(run):
    return list(csv.DictReader((run / "health.csv").open()))


@pytest.mark.parametrize("algo, scale", [("td3", 1), ("sac", 5)])
def test_vice_run_relabels_its_buffer_and_saves_versions(tmp_path, demo_clf, algo, scale):
    demos, clf = demo_clf
    run = tmp_path / "run"
    s = spec(clf, "vice", algo=algo)
    if scale != 1:  # relabelled rewards are scaled as the env's are
        s = RunSpec.from_dict({**s.to_dict(), "overrides": {**TINY[algo], "reward_scale": scale}})
    res = train_run(s, run)
    assert res["refine"]["refine_rounds"] == 3 and res["refine"]["labels_used"] == 0
    versions = sorted(p.name for p in (run / "classifiers").iterdir())
    assert versions == [f"step-{s:09d}.pt" for s in (200, 400, 600)]
    rows = _health(run)
    assert set(REFINE_FIELDS) <= set(rows[0]) and int(rows[-1]["refine_rounds"]) == 3
    assert float(rows[-1]["refine_loss"]) > 0
    final = SuccessClassifier.load(run / "classifier.pt")
    assert final.metadata["refined"]["step"] == 600
    # the replay buffer holds the final classifier's rewards of every stored frame
    ckpt = run / "checkpoints" / "step-000000600"
    with (ckpt / "replay_buffer.pkl").open("rb") as f:
        rb = pickle.load(f)
    with np.load(ckpt / STATE_FILE) as z:
        store = z["store"]
    n = rb.pos
    assert store.shape[0] == n == 600
    ref = OnlineClassifier(final)
    want = scale * (2 * ref.heads_from_embedding(store.reshape(-1, *store.shape[2:])) - 1)
    got = rb.rewards[:n].reshape(-1)
    np.testing.assert_allclose(got, want, atol=2e-2 * scale)
    # ... and not the rewards the first classifier gave
    first = OnlineClassifier(SuccessClassifier.load(clf))
    old = scale * (2 * first.heads_from_embedding(store.reshape(-1, *store.shape[2:])) - 1)
    assert np.abs(old - got).max() > 1e-2
    ev = evaluate_run(run, episodes=1, progress=False)
    assert 0 <= ev["success_rate"] <= 1
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["spec"]["refine"] == "vice" and cfg["refine"]["demos"] == demos


def test_query_run_counts_labels_against_its_budget(tmp_path, demo_clf):
    _, clf = demo_clf
    run = tmp_path / "run"
    res = train_run(spec(clf, "query", queries=5), run)
    assert res["refine"]["labels_used"] == 5  # 3 rounds of ceil(5 / 3) = 2, capped at 5
    asked = sorted((run / "queries").iterdir())
    n = 0
    for f in asked:
        with np.load(f) as z:
            assert z["frames"].shape[1:] == (160, 160, 3) and z["frames"].dtype == np.uint8
            assert len(z["labels"]) == len(z["p"])
            n += len(z["labels"])
    assert n == 5
    assert [int(r["labels_used"]) for r in _health(run)] == [2, 4, 5]


def test_ppo_refines_between_rollouts(tmp_path, demo_clf):
    _, clf = demo_clf
    res = train_run(spec(clf, "vice", algo="ppo", steps=512), tmp_path / "run")
    assert res["refine"]["refine_rounds"] >= 2


def test_a_resumed_run_resumes_its_classifier_version(tmp_path, demo_clf):
    _, clf = demo_clf
    run = tmp_path / "run"
    train_run(spec(clf, "vice", steps=400), run)
    res = train_run(spec(clf, "vice", steps=600), run, resume=True)
    assert res["resumed_from"] == 400
    assert res["refine"]["refine_rounds"] == 3  # two before the resume, one after
    steps = [int(r["clf_step"]) for r in _health(run)]
    assert steps == [200, 400, 600]
    # the 400-step version was the one the resumed run started from
    assert (run / "classifiers" / "step-000000400.pt").exists()


def test_bad_refinement_input_is_refused_before_any_work(tmp_path, demo_clf):
    _, clf = demo_clf
    with pytest.raises(ConfigError, match="needs a visual reward"):
        RunSpec(task="pendulum", algo="td3", reward="dense", seed=0, steps=10, refine="vice")
    with pytest.raises(UnknownNameError, match="Did you mean 'vice'"):
        spec(clf, "vise")
    with pytest.raises(ConfigError, match="queries must be an integer >= 0"):
        spec(clf, "query", queries=-1)
    with pytest.raises(ConfigError, match="refine_every must be a positive integer"):
        RunSpec(task="pendulum", algo="td3", reward="visual-dense", seed=0, steps=10,
                classifier=clf, refine="vice", refine_every=0)
    with pytest.raises(ConfigError, match=r"unknown refine option 'update' \(did you mean "
                       r"'updates'\?\); the options are updates, batch_size"):
        spec(clf, "vice", refine_options={"update": 3})
    with pytest.raises(ConfigError, match=r"refine option window must be an integer, got 2\.5"):
        spec(clf, "vice", refine_options={"window": 2.5})
    with pytest.raises(ConfigError, match="updates >= 1"):
        spec(clf, "vice", refine_options={"updates": 0})
    with pytest.raises(ConfigError, match="are for a refining run"):
        RunSpec(task="pendulum", algo="td3", reward="visual-dense", seed=0, steps=10,
                classifier=clf, refine_options={"updates": 3})
    with pytest.raises(ConfigError, match="refine_every 200 is for a refining run"):
        spec(clf, "off")
    out = tmp_path / "run"
    rc = main(["train", "--task", "pendulum", "--algo", "td3", "--reward", "visual-dense",
               "--classifier", clf, "--refine", "vice", "--demos", str(tmp_path / "none.h5"),
               "--steps", "100", "--out", str(out), "--quiet"])
    assert rc == 2 and not out.exists()
    rc = main(["train", "--task", "pendulum", "--algo", "td3", "--reward", "visual-dense",
               "--classifier", clf, "--refine", "vice", "--refine-opt", "windo=5",
               "--steps", "100", "--out", str(out), "--quiet"])
    assert rc == 2 and not out.exists()


def test_refine_options_reach_the_refiner_and_its_record(tmp_path, demo_clf):
    _, clf = demo_clf
    run = tmp_path / "run"
    rc = main(["train", "--task", "pendulum", "--algo", "td3", "--reward", "visual-dense",
               "--classifier", clf, "--refine", "vice", "--refine-every", "200",
               "--refine-opt", "updates=3", "--refine-opt", "window=150", "--steps", "400",
               "--eval-every", "200", "--eval-episodes", "1", "--checkpoint-every", "200",
               "--out", str(run), "--quiet", "learning_starts=50", "batch_size=32",
               "policy_kwargs={net_arch: [16]}"])
    assert rc == 0
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["spec"]["refine_options"] == {"updates": 3, "window": 150}
    assert cfg["refine"]["settings"]["updates"] == 3 and cfg["refine"]["settings"]["window"] == 150
    with np.load(run / "checkpoints" / "step-000000400" / STATE_FILE) as z:
        assert len(z["recent"]) == 150  # the negatives' window holds the last 150 steps


def test_refine_is_a_grid_axis_of_the_visual_runs(tmp_path):
    from visreward.study.config import parse_config
    from visreward.study.runner import run_specs
    from visreward.study.store import Store

    cfg = parse_config({"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"],
                        "rewards": ["dense", "visual-dense", "visual-progress"], "seeds": [0],
                        "steps": {"pendulum": 10}, "refine": ["off", "vice"],
                        "refine_every": 5})
    specs = run_specs(cfg, Store(tmp_path))
    assert [s.slug for s in specs] == [
        "pendulum/sac/dense/seed0", "pendulum/sac/visual-dense@tcnn/seed0",
        "pendulum/sac/visual-dense@tcnn+vice/seed0", "pendulum/sac/visual-progress@tcnn/seed0",
        "pendulum/sac/visual-progress@tcnn+vice/seed0"]
    # the runs that do not refine keep the default settings (and so their stored digests)
    assert [s.refine_every for s in specs] == [2500, 2500, 5, 2500, 5]
    with pytest.raises(ConfigError, match="Did you mean 'query'"):
        parse_config({**cfg.to_dict(), "refine": ["querry"]})
    opts = run_specs(parse_config({**cfg.to_dict(), "refine_options": {"updates": 7}}),
                     Store(tmp_path))
    assert [s.refine_options for s in opts] == [{}, {}, {"updates": 7}, {}, {"updates": 7}]
    with pytest.raises(ConfigError, match="unknown refine option 'mix'"):
        parse_config({**cfg.to_dict(), "refine_options": {"mix": 1}})


def test_a_study_with_refinement_reports_the_modes_side_by_side(tmp_path):
    from ..study.conftest import TINY_OVERRIDES, cli

    out = tmp_path / "s"
    over = []
    for o in [*TINY_OVERRIDES, "rewards=[dense, visual-dense]", "refine=[off, vice, query]",
              "refine_every=100", "queries=4"]:
        over += ["--override", o]
    r = cli("study", "run", "quick", "--out", str(out), "--workers", "2", *over)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = (out / "report.md").read_text()
    assert "## Refinement" in report
    section = report.split("## Refinement")[1]
    for mode in ("| off |", "| vice |", "| query |"):
        assert mode in section
    run = out / "runs" / "pendulum/sac/visual-dense@fast+query/seed0"
    res = json.loads((run / "result.json").read_text())
    # one frame per finished episode is a candidate: two 100-step episodes, two labels
    asked = sum(len(np.load(f)["labels"]) for f in (run / "queries").iterdir())
    assert res["train"]["refine"]["labels_used"] == asked == 2
    # Table 4 holds the paper's system only: one visual-dense row per task and algorithm
    table4 = report.split("## Table 4")[1].split("##")[0]
    assert table4.count("vice") == 0


def test_a_run_shorter_than_its_health_interval_writes_one_row(tmp_path, demo_clf):
    _, clf = demo_clf
    s = RunSpec(task="pendulum", algo="td3", reward="visual-dense", seed=0, steps=300,
                classifier=clf, overrides=TINY["td3"], eval_every=5000, eval_episodes=1,
                checkpoint_every=5000, refine="vice", refine_every=200)
    res = train_run(s, tmp_path / "run")
    rows = _health(tmp_path / "run")
    assert [int(r["step"]) for r in rows] == [300] and int(rows[0]["clf_step"]) == 200
    assert res["health"]["tp"] + res["health"]["fp"] + res["health"]["fn"] + \
        res["health"]["tn"] == 300
