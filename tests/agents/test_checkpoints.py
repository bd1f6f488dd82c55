"""Checkpoints as one unit, the fallback from a damaged one, and run-folder locks."""

import json
import os
import pickle
import shutil
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest

from visreward.agents.callbacks import PROGRESS_FILE, RunProgress
from visreward.agents.checkpoints import (
    KEEP,
    checkpoints,
    load_buffer,
    load_latest,
    save_checkpoint,
)
from visreward.agents.train import train_run
from visreward.errors import CheckpointMismatch
from visreward.locks import FolderLock, LockedError

from .test_agents import tiny_spec


def _interrupted(tmp_path):
    """A run trained to 300 steps (checkpoints at 200 and 300) that looks interrupted."""
    out = tmp_path / "run"
    train_run(tiny_spec("sac", steps=300), out)
    (out / "train.json").unlink()
    return out


def test_last_two_checkpoints_are_kept_as_units(tmp_path):
    out = _interrupted(tmp_path)
    refs = checkpoints(out / "checkpoints")
    assert [r.step for r in refs] == [300, 200] and KEEP == 2
    for r in refs:
        state = json.loads((r.path / "state.json").read_text())
        assert state["num_timesteps"] == r.step
        assert set(state["files"]) == {"model.zip", "replay_buffer.pkl"}
        # one env, one transition per step; SB3 calls callbacks before it stores the step's
        # transition, so a periodic checkpoint holds one less than the final one
        assert state["buffer_size"] == (r.step if r.step == 300 else r.step - 1)
    assert not [p for p in (out / "checkpoints").iterdir() if ".tmp" in p.name]


def test_an_interrupted_run_says_how_far_it_got(tmp_path):
    out = _interrupted(tmp_path)
    row = json.loads((out / PROGRESS_FILE).read_text())
    assert row["step"] == row["steps"] == 300 and row["left_s"] == 0 and row["steps_per_s"] > 0


def test_progress_is_written_every_interval_and_printed_when_due(tmp_path, capsys):
    """Real SAC on Pendulum: the file follows each interval and training's end; a line is
    printed only once ``log_every_s`` has passed (0: at every write; 1 hour: never)."""
    from stable_baselines3 import SAC

    from visreward.agents.spec import env_factory

    model = SAC("MlpPolicy", env_factory(tiny_spec("sac"))(), learning_starts=10_000, seed=0)
    steps = []

    class Seen(RunProgress):
        def write(self):
            row = super().write()
            steps.append(row["step"])
            return row

    model.learn(250, callback=Seen(tmp_path / "p.json", 100, 1000, "x/seed0", log_every_s=0))
    assert steps == [100, 200, 250]
    row = json.loads((tmp_path / "p.json").read_text())
    assert row["steps"] == 1000
    assert row["left_s"] == pytest.approx(750 / row["steps_per_s"], abs=0.06)  # both rounded
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and lines[-1].endswith("x/seed0: step 250 of 1000 (25%), "
                                                  f"{row['steps_per_s']:.1f} steps/s, about "
                                                  f"{row['left_s'] / 60:.1f} min left")
    model.learn(100, reset_num_timesteps=False,
                callback=RunProgress(tmp_path / "p.json", 100, 1000, "x", log_every_s=3600))
    assert json.loads((tmp_path / "p.json").read_text())["step"] == 350
    assert capsys.readouterr().out == ""


def test_the_buffer_is_saved_as_its_filled_rows_and_loads_whole(tmp_path):
    """A checkpoint pickles the rows the buffer has filled, not its empty slots; loaded, the
    buffer equals the one saved, at its full capacity, and the model's own is untouched."""
    from stable_baselines3 import SAC

    from visreward.agents.spec import env_factory

    model = SAC("MlpPolicy", env_factory(tiny_spec("sac"))(), buffer_size=5000,
                learning_starts=10_000, seed=0)
    model.learn(120)
    rb = model.replay_buffer
    before = {k: getattr(rb, k).copy() for k in ("observations", "actions", "rewards")}
    ckpt = save_checkpoint(model, tmp_path / "ck")
    assert all(getattr(rb, k).shape[0] == 5000 for k in before)  # restored after the save
    with (ckpt / "replay_buffer.pkl").open("rb") as f:
        saved = pickle.load(f)
    assert saved.observations.shape[0] == rb.pos == 120 and saved.buffer_size == 5000
    other = SAC("MlpPolicy", env_factory(tiny_spec("sac"))(), buffer_size=5000, seed=1)
    load_buffer(other, ckpt / "replay_buffer.pkl")
    got = other.replay_buffer
    assert got.pos == 120 and not got.full
    for k, arr in before.items():
        assert getattr(got, k).shape == arr.shape and np.array_equal(getattr(got, k), arr)


def test_damaged_checkpoint_falls_back_to_the_older_one(tmp_path):
    out = _interrupted(tmp_path)
    newest = out / "checkpoints" / "step-000000300"
    buf = newest / "replay_buffer.pkl"
    buf.write_bytes(buf.read_bytes()[: buf.stat().st_size // 2])  # truncated by a crash
    res = train_run(tiny_spec("sac", steps=400), out, resume=True)
    assert res["resumed_from"] == 200 and res["steps"] == 400
    assert [p.name.split("-")[1] for p in (out / "checkpoints" / "damaged").iterdir()] == [
        "000000300"]
    steps = [int(r.split(",")[0]) for r in (out / "curve.csv").read_text().split()[1:]]
    assert steps == [0, 100, 200, 300, 400]  # the step-0 point, then one per 100 steps


def test_a_pair_from_different_steps_is_refused(tmp_path):
    """Files that are whole but belong to another step (state rewritten to match their
    hashes) are caught by the model's and the buffer's own step counts."""
    out = _interrupted(tmp_path)
    ck = out / "checkpoints"
    new, old = ck / "step-000000300", ck / "step-000000200"
    shutil.copy(old / "model.zip", new / "model.zip")  # a model of step 200 beside step 300
    state = json.loads((new / "state.json").read_text())
    state["files"]["model.zip"] = json.loads((old / "state.json").read_text())["files"][
        "model.zip"]
    (new / "state.json").write_text(json.dumps(state))
    res = train_run(tiny_spec("sac", steps=400), out, resume=True)
    assert res["resumed_from"] == 200


class _Model:
    """What save_checkpoint and load_latest need of a model: a step count and a save."""

    replay_buffer = None

    def __init__(self, step):
        self.num_timesteps = step

    def save(self, path):
        path.write_bytes(b"weights")


def _two_checkpoints(tmp_path):
    folder = tmp_path / "checkpoints"
    for step in (100, 200):
        save_checkpoint(_Model(step), folder)
    return folder


def test_a_checkpoint_of_another_kind_of_run_is_an_error_not_damage(tmp_path):
    """A whole checkpoint that its load refuses (CheckpointMismatch, e.g. one without the
    demonstrations this run needs) stops the resume with an error naming it and why; it is
    neither moved to damaged/ nor skipped for the older one."""
    folder = _two_checkpoints(tmp_path)
    tried = []

    def load(ref):
        tried.append(ref.step)
        raise CheckpointMismatch("its replay buffer holds no demonstration transitions")

    with pytest.raises(CheckpointMismatch, match=r"step-000000200 cannot resume this run: "
                       r"its replay buffer holds no demonstration transitions"):
        load_latest(folder, load, log=tried.append)
    assert tried == [200]
    assert [r.step for r in checkpoints(folder)] == [200, 100]
    assert not (folder / "damaged").exists()


@pytest.mark.parametrize("error", [
    pickle.UnpicklingError("pickle data was truncated"), EOFError("Ran out of input"),
    zipfile.BadZipFile("File is not a zip file"), ValueError("model.zip is at step 3"),
    OSError("Input/output error")])
def test_an_unreadable_checkpoint_falls_back_to_the_older_one(tmp_path, error):
    folder = _two_checkpoints(tmp_path)
    logged = []

    def load(ref):
        if ref.step == 200:
            raise error
        return _Model(ref.step)

    model, state = load_latest(folder, load, log=logged.append)
    assert model.num_timesteps == state["num_timesteps"] == 100
    assert [p.name[:len("step-000000200")] for p in (folder / "damaged").iterdir()] == [
        "step-000000200"]
    assert len(logged) == 1 and str(error) in logged[0]


def test_a_bug_in_the_load_is_not_taken_for_a_damaged_checkpoint(tmp_path):
    folder = _two_checkpoints(tmp_path)

    def load(ref):
        raise TypeError("load() got an unexpected keyword argument")

    with pytest.raises(TypeError):
        load_latest(folder, load, log=lambda msg: None)
    assert not (folder / "damaged").exists()


def test_run_folder_lock_names_its_holder_and_is_taken_over_when_it_dies(tmp_path):
    folder = tmp_path / "run"
    code = ("import sys, time\nfrom visreward.locks import FolderLock\n"
            f"FolderLock({str(folder)!r}, 'run folder').acquire()\n"
            "print('held', flush=True)\ntime.sleep(600)\n")
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LockedError, match=f"in use by process {holder.pid} "):
            FolderLock(folder, "run folder").acquire()
        with pytest.raises(LockedError, match="run folder"):
            train_run(tiny_spec("sac", steps=100), folder)
    finally:
        holder.kill()
        holder.wait()
    # the kernel dropped the dead holder's lock: the next writer takes it over
    t0 = time.time()
    with FolderLock(folder, "run folder", wait=5), FolderLock(folder, "run folder"):
        assert json.loads((folder / ".lock").read_text())["pid"] == os.getpid()  # re-entrant
    assert time.time() - t0 < 5
    assert (folder / ".lock").read_text() == ""  # released: no holder named
