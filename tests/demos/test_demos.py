import os

import h5py
import numpy as np
import pytest

from visreward.cli import main
from visreward.demos.collect import WANDER_HOLD, collect, record_episode
from visreward.demos.dataset import load_dataset, save_dataset
from visreward.errors import ConfigError, DatasetError
from visreward.tasks import get_task
from visreward.tasks.rendering import render_rgb


@pytest.fixture(scope="module")
def pendulum_ds():
    return collect(get_task("pendulum"), 2, seed=5, random_episodes=1, progress=False)


def test_dataset_contents(pendulum_ds):
    ds = pendulum_ds
    assert [e.kind for e in ds.episodes] == ["expert", "expert", "random"]
    e = ds.episodes[0]
    assert e.frames.shape == (100, 160, 160, 3) and e.frames.dtype == np.uint8
    np.testing.assert_allclose(e.progress, np.arange(100) / 99, rtol=1e-6)
    np.testing.assert_array_equal(e.success, e.measures < 0.15)
    np.testing.assert_array_equal(e.sparse, np.where(e.success, 0.0, -1.0))
    np.testing.assert_allclose(e.dense, -e.measures, rtol=1e-6)
    fs = ds.frame_set()
    assert len(fs) == 300 and fs.episode.max() == 2
    assert ds.task["name"] == "pendulum"
    assert "versions" in ds.created_by


def test_same_seed_same_arrays(pendulum_ds):
    again = collect(get_task("pendulum"), 2, seed=5, random_episodes=1, progress=False)
    for a, b in zip(pendulum_ds.episodes, again.episodes, strict=True):
        for name in ("frames", "success", "states", "actions", "measures"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert pendulum_ds.fingerprint() == again.fingerprint()


def _same_episodes(a, b):
    assert [(e.kind, e.seed) for e in a.episodes] == [(e.kind, e.seed) for e in b.episodes]
    for x, y in zip(a.episodes, b.episodes, strict=True):
        for name in ("frames", "success", "states", "actions", "measures", "reset_state"):
            np.testing.assert_array_equal(getattr(x, name), getattr(y, name))


def test_workers_record_the_same_episodes_in_the_same_order(pendulum_ds):
    two = collect(get_task("pendulum"), 2, seed=5, random_episodes=1, progress=False,
                  workers=2)
    _same_episodes(pendulum_ds, two)
    # a task made in code, not registered under its name, is recorded in this process
    import dataclasses

    mine = dataclasses.replace(get_task("pendulum"), name="my-pendulum")
    _same_episodes(pendulum_ds, collect(mine, 2, seed=5, random_episodes=1, progress=False,
                                        workers=2))


def test_expert_options_build_the_expert_of_every_episode_in_every_worker():
    """``expert_options={"corner": 1}`` records the episodes of Pusher's expert held to
    that corner (the actions PusherExpert(corner=1) takes), in this process and in
    workers, and the dataset's config says so; the other corner acts otherwise."""
    import dataclasses
    from functools import partial

    from visreward.tasks.experts import PusherExpert

    task = get_task("pusher")
    one = collect(task, 2, seed=3, progress=False, expert_options={"corner": 1})
    assert one.config["expert_options"] == {"corner": 1}
    _same_episodes(one, collect(task, 2, seed=3, progress=False, workers=2,
                                expert_options={"corner": 1}))
    held = dataclasses.replace(task, name="my-pusher", expert=partial(PusherExpert, corner=1))
    _same_episodes(one, collect(held, 2, seed=3, progress=False))
    other = collect(task, 1, seed=3, progress=False, expert_options={"corner": -1})
    assert not np.allclose(one.episodes[0].actions, other.episodes[0].actions)
    assert "expert_options" not in collect(get_task("pendulum"), 1, progress=False).config


@pytest.mark.parametrize("task, options, message", [
    ("pusher", {"corner": 2}, r"expert options \{'corner': 2\} of task 'pusher': corner must "
                              r"be None, 1 or -1, got 2"),
    ("pusher", {"bogus": 1}, r"of task 'pusher': .*unexpected keyword argument 'bogus'"),
    ("pusher", [1], r"expert options of 'pusher' must be a mapping, got \[1\]"),
])
def test_bad_expert_options_are_refused_before_any_episode(task, options, message):
    with pytest.raises(ConfigError, match=message):
        collect(get_task(task), 1, progress=False, expert_options=options)


def test_frames_show_the_state_after_the_step():
    task = get_task("reacher")
    env = task.make_env()
    ep = record_episode(task, env, seed=2, kind="random")
    env2 = task.make_env()
    env2.reset(seed=2)
    for t in range(5):
        env2.step(ep.actions[t])
    frame = render_rgb(env2)
    np.testing.assert_array_equal(frame, ep.frames[4])
    assert not np.array_equal(frame, ep.frames[3])
    env.close()
    env2.close()


def test_roundtrip_and_validation(tmp_path, pendulum_ds):
    path = save_dataset(pendulum_ds, tmp_path / "d.h5")
    back = load_dataset(path)
    assert back.fingerprint() == pendulum_ds.fingerprint()
    assert back.task == pendulum_ds.task
    assert [p.name for p in tmp_path.iterdir()] == ["d.h5"]  # no temp file left

    truncated = tmp_path / "trunc.h5"
    truncated.write_bytes(path.read_bytes()[: os.path.getsize(path) // 2])
    with pytest.raises(DatasetError, match=r"trunc\.h5"):
        load_dataset(truncated)

    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(DatasetError, match="not a visreward demonstration file"):
        load_dataset(foreign)

    wrong = tmp_path / "wrong.h5"
    wrong.write_bytes(path.read_bytes())
    with h5py.File(wrong, "r+") as f:
        f.attrs["format_version"] = 99
    with pytest.raises(DatasetError, match="version 99"):
        load_dataset(wrong)

    with pytest.raises(DatasetError, match="does not exist"):
        load_dataset(tmp_path / "missing.h5")


def test_wander_episodes_hold_each_random_action_and_round_trip(tmp_path):
    ds = collect(get_task("pendulum"), 1, seed=7, random_episodes=1, wander_episodes=2,
                 progress=False)
    assert [e.kind for e in ds.episodes] == ["expert", "random", "wander", "wander"]
    assert [e.seed for e in ds.episodes] == [7, 8, 9, 10]
    assert ds.config["wander_episodes"] == 2 and ds.config["wander_hold"] == WANDER_HOLD
    for e in ds.episodes[2:]:
        blocks = e.actions.reshape(-1, WANDER_HOLD, *e.actions.shape[1:])
        assert (blocks == blocks[:, :1]).all()  # held within each block of WANDER_HOLD steps
        assert len({tuple(b[0]) for b in blocks}) > 1  # and drawn afresh between blocks
    # labelled by the simulator like every negative, saved and read back, reproducible
    assert ds.episodes[2].success.tolist() == (ds.episodes[2].measures < 0.15).tolist()
    save_dataset(ds, tmp_path / "w.h5")
    back = load_dataset(tmp_path / "w.h5")
    assert [e.kind for e in back.episodes] == [e.kind for e in ds.episodes]
    again = collect(get_task("pendulum"), 1, seed=7, random_episodes=1, wander_episodes=2,
                    progress=False)
    np.testing.assert_array_equal(again.episodes[3].frames, ds.episodes[3].frames)
    assert "wander_episodes" not in collect(get_task("pendulum"), 1, seed=7,
                                            progress=False).config


def test_bad_counts():
    with pytest.raises(ConfigError, match="episodes must be an integer >= 1, got 0"):
        collect(get_task("pendulum"), 0)
    with pytest.raises(ConfigError, match="random_episodes"):
        collect(get_task("pendulum"), 1, random_episodes=-1)
    with pytest.raises(ConfigError, match="wander_episodes must be an integer >= 0, got -2"):
        collect(get_task("pendulum"), 1, wander_episodes=-2)
    with pytest.raises(ConfigError, match="workers must be an integer >= 1, got 0"):
        collect(get_task("pendulum"), 1, workers=0)


def test_cli_collect_and_show(tmp_path, capsys):
    out = tmp_path / "p.h5"
    assert main(["demos", "collect", "--task", "pendulum", "--episodes", "1",
                 "--out", str(out)]) == 0
    assert load_dataset(out).episodes[0].episode_success
    png = tmp_path / "sheet.png"
    assert main(["demos", "show", str(out), "--out", str(png)]) == 0
    from PIL import Image

    assert Image.open(png).size[0] > 160


def test_cli_errors_leave_no_file(tmp_path, capsys):
    assert main(["demos", "collect", "--task", "pendlum", "--out", str(tmp_path / "a.h5")]) == 2
    assert "Did you mean 'pendulum'" in capsys.readouterr().err
    # /proc/self is unwritable even for root (a chmod'ed folder is not)
    assert main(["demos", "collect", "--task", "pendulum", "--out", "/proc/self/a.h5"]) == 2
    assert "not writable" in capsys.readouterr().err
    (tmp_path / "afile").write_text("x")
    assert main(["demos", "collect", "--task", "pendulum",
                 "--out", str(tmp_path / "afile" / "sub" / "a.h5")]) == 2
    assert "is a file" in capsys.readouterr().err
    assert main(["demos", "collect", "--task", "pusher", "--expert-opt", "corner=2",
                 "--out", str(tmp_path / "b.h5")]) == 2
    assert "corner must be None, 1 or -1, got 2" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["afile"]
    with pytest.raises(SystemExit):
        main(["demos", "collect", "--task", "pendulum", "--episodes", "-3", "--out", "x.h5"])


def test_slow_expert_episodes_take_longer_to_the_goal_and_round_trip(tmp_path):
    """slow-expert episodes run the expert with every action scaled by one factor drawn
    from the episode's seed: the same approach over more frames; recorded in the config,
    saved and read back with their kind, reproducible."""
    from visreward.demos.collect import SLOW_EXPERT_SCALES

    task = get_task("fetch-reach")
    ds = collect(task, 2, seed=3, slow_episodes=2, progress=False)
    assert [e.kind for e in ds.episodes] == ["expert", "expert", "slow-expert", "slow-expert"]
    assert ds.config["slow_episodes"] == 2
    assert tuple(ds.config["slow_scales"]) == SLOW_EXPERT_SCALES
    first = [int(np.argmax(e.success)) if e.success.any() else 100 for e in ds.episodes]
    assert max(first[:2]) < min(first[2:]), first  # slower to the goal than any expert
    hi = SLOW_EXPERT_SCALES[1]
    for e in ds.episodes[2:]:
        assert np.abs(e.actions).max() <= hi + 1e-6 and e.episode_success
    save_dataset(ds, tmp_path / "s.h5")
    assert [e.kind for e in load_dataset(tmp_path / "s.h5").episodes] == [
        e.kind for e in ds.episodes]
    again = collect(task, 2, seed=3, slow_episodes=2, progress=False)
    np.testing.assert_array_equal(again.episodes[3].actions, ds.episodes[3].actions)
    assert "slow_episodes" not in collect(get_task("pendulum"), 1, seed=7,
                                          progress=False).config
