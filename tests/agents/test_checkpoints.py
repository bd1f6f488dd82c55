"""Checkpoints as one unit, the fallback from a damaged one, and run-folder locks."""

import json
import os
import shutil
import subprocess
import sys
import time

import pytest

from visreward.agents.checkpoints import KEEP, checkpoints
from visreward.agents.train import train_run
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
    assert steps == [100, 200, 300, 400]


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
