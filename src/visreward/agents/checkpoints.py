"""Resumable checkpoints: model, replay buffer and state written and checked as one unit.

Layout of a run's ``checkpoints/`` folder::

    step-000010000/    one checkpoint: the step count is its name
        model.zip          the SB3 model
        replay_buffer.pkl  off-policy runs (the rows it has filled; see save_checkpoint)
        classifier.pt, refine_state.npz   refining runs (visreward.refine)
        state.json         step, wall time, size and SHA-256 of each file above
    step-000020000/    the newest; the last KEEP checkpoints are kept
    damaged/           checkpoints that failed their check on resume (kept for a look)

A checkpoint is written into a temporary folder, its files fsynced, and the folder renamed
into place as a whole (:func:`visreward.io.atomic_dir`), so a kill at any moment leaves
either the whole checkpoint or none of it. On resume :func:`load_latest` checks each
checkpoint, newest first (the files' hashes, the model's and the buffer's step counts
against the state's), moves a damaged one aside and falls back to the older one. A whole
checkpoint that cannot serve the run (written by another kind of run:
:class:`~visreward.errors.CheckpointMismatch`) stops the resume with an error instead.
Checkpoints of the layout before this one (``model.zip`` and ``state.json`` directly in
``checkpoints/``) are read as the oldest candidate.

Loading a checkpoint unpickles it (SB3's format): load only run folders you trust.
"""

from __future__ import annotations

import json
import pickle
import shutil
import time
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from visreward.errors import CheckpointError, CheckpointMismatch
from visreward.io import atomic_dir, file_sha256, fsync_path, read_json

KEEP = 2
"""How many checkpoints a run keeps (the newest and the one before it)."""
FORMAT = 2
DAMAGE: tuple[type[Exception], ...] = (ValueError, OSError, EOFError, KeyError,
                                       pickle.UnpicklingError, zipfile.BadZipFile,
                                       CheckpointError)
"""What reading a damaged checkpoint raises: :func:`check`'s and the step counts' refusals
(``ValueError``), unreadable or truncated files, bad pickles and zips (SB3's model and
buffer, the refinement's ``.npz``), a bad classifier file. Anything else a ``load`` raises
(a bug, a :class:`CheckpointMismatch`) is not taken for damage."""


BUFFER_ROWS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
"""SB3 ``ReplayBuffer`` arrays of one row per slot (``buffer_size`` rows, zeros until filled)."""


@contextmanager
def filled_rows_only(rb: Any) -> Iterator[None]:
    """While it is saved: ``rb``'s row arrays cut to the rows it has filled (views, nothing
    copied), so that a 5000-step run's pickle holds 5000 rows, not SB3's million slots
    (284 MB for Fetch's recipe); restored after. :func:`load_buffer` grows them back."""
    n = rb.buffer_size if rb.full else rb.pos
    whole = {name: arr for name in BUFFER_ROWS
             if isinstance(arr := getattr(rb, name, None), np.ndarray)
             and arr.shape[0] == rb.buffer_size > n}
    for name, arr in whole.items():
        setattr(rb, name, arr[:n])
    try:
        yield
    finally:
        for name, arr in whole.items():
            setattr(rb, name, arr)


def load_buffer(model: Any, path: Path) -> None:
    """``model.load_replay_buffer(path)``, its row arrays grown back to ``buffer_size`` with
    zero rows past the filled ones, as SB3 allocates them: the buffer is the one saved
    (a pickle of whole arrays, as older checkpoints hold, loads unchanged)."""
    model.load_replay_buffer(path)
    rb = model.replay_buffer
    for name in BUFFER_ROWS:
        arr = getattr(rb, name, None)
        if isinstance(arr, np.ndarray) and arr.shape[0] < rb.buffer_size:
            grown = np.zeros((rb.buffer_size, *arr.shape[1:]), dtype=arr.dtype)
            grown[: arr.shape[0]] = arr
            setattr(rb, name, grown)


def step_dir(folder: Path, step: int) -> Path:
    return folder / f"step-{int(step):09d}"


def save_checkpoint(model: Any, folder: Path, extra: dict[str, Any] | None = None,
                    write_files: Callable[[Path], None] | None = None) -> Path:
    """Write ``model`` (and its replay buffer) at its step as one checkpoint unit; keep the
    newest :data:`KEEP`. ``extra`` goes into ``state.json`` (e.g. the wall time so far);
    ``write_files(folder)`` adds files of its own to the unit (a refining run's classifier
    version and stored embeddings), hashed and checked like the others."""
    step = int(model.num_timesteps)
    target = step_dir(folder, step)
    staging = target.with_name(target.name + ".new")
    shutil.rmtree(staging, ignore_errors=True)  # left by a kill during a replacement
    dest = staging if target.exists() else target
    with atomic_dir(dest) as tmp:
        model.save(tmp / "model.zip")
        rb = getattr(model, "replay_buffer", None)
        if rb is not None:
            with filled_rows_only(rb):
                model.save_replay_buffer(tmp / "replay_buffer.pkl")
        if write_files is not None:
            write_files(tmp)
        files = {
            p.name: {"size": p.stat().st_size, "sha256": file_sha256(p)}
            for p in sorted(tmp.iterdir())
        }
        state = {
            "format": FORMAT,
            "num_timesteps": step,
            "buffer_size": int(rb.size()) if rb is not None else None,
            "files": files,
            "saved": time.strftime("%Y-%m-%d %H:%M:%S"),
            **(extra or {}),
        }
        (tmp / "state.json").write_text(json.dumps(state, indent=2))
    if dest is staging:  # the same step again (e.g. after falling back): replace it
        old = target.with_name(target.name + ".old.tmp")
        shutil.rmtree(old, ignore_errors=True)
        target.rename(old)
        staging.rename(target)
        shutil.rmtree(old, ignore_errors=True)
    fsync_path(folder)
    for stale in [c for c in checkpoints(folder) if not c.legacy][KEEP:]:
        shutil.rmtree(stale.path, ignore_errors=True)
    for legacy in ("model.zip", "replay_buffer.pkl", "state.json", "wall.json"):
        (folder / legacy).unlink(missing_ok=True)  # superseded by a checkpoint unit
    return target


@dataclass(frozen=True)
class CheckpointRef:
    path: Path
    step: int
    legacy: bool = False

    @property
    def model(self) -> Path:
        return self.path / "model.zip"

    @property
    def buffer(self) -> Path:
        return self.path / "replay_buffer.pkl"

    def state(self) -> dict[str, Any]:
        d = read_json(self.path / "state.json")
        if not isinstance(d, dict):
            raise ValueError("state.json is not an object")
        if self.legacy and (self.path / "wall.json").exists():
            d.setdefault("wall_s", read_json(self.path / "wall.json")["wall_s"])
        return d


def checkpoints(folder: Path) -> list[CheckpointRef]:
    """The checkpoints in ``folder``, newest first (a legacy flat one last)."""
    out = []
    if folder.is_dir():
        for p in folder.glob("step-*"):
            tail = p.name[len("step-"):]
            if p.is_dir() and tail.isdigit():
                out.append(CheckpointRef(p, int(tail)))
    out.sort(key=lambda c: c.step, reverse=True)
    if (folder / "state.json").exists() and (folder / "model.zip").exists():
        try:
            step = int(read_json(folder / "state.json")["num_timesteps"])
        except (ValueError, KeyError, TypeError):
            step = -1
        out.append(CheckpointRef(folder, step, legacy=True))
    return out


def check(ref: CheckpointRef) -> dict[str, Any]:
    """The state of ``ref`` when its files are whole and belong to its step; else
    ``ValueError`` saying what is wrong."""
    try:
        state = ref.state()
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"state.json unreadable ({exc})") from None
    if int(state.get("num_timesteps", -1)) != ref.step:
        raise ValueError(f"state.json is for step {state.get('num_timesteps')}, not {ref.step}")
    for name, meta in (state.get("files") or {}).items():
        p = ref.path / name
        if not p.exists():
            raise ValueError(f"{name} is missing")
        if p.stat().st_size != meta["size"] or file_sha256(p) != meta["sha256"]:
            raise ValueError(f"{name} does not match its recorded size and hash")
    return state


def load_latest(folder: Path, load: Any, log: Any = print) -> tuple[Any, dict[str, Any]] | None:
    """The newest checkpoint of ``folder`` that checks out, loaded by ``load(ref)`` (which
    returns the model, its buffer loaded); ``None`` when there is none. A damaged
    checkpoint (:data:`DAMAGE`) is moved to ``damaged/`` and the next older one is tried.

    ``load`` raises :class:`CheckpointMismatch` for a checkpoint that is whole but cannot
    serve this run (e.g. without the demonstrations it needs): that is re-raised naming
    the checkpoint, which stays where it is (an older one of the same run would not serve
    either, and starting over would discard the run's training)."""
    for ref in checkpoints(folder):
        try:
            state = check(ref)
            model = load(ref)
            if int(model.num_timesteps) != ref.step:
                raise ValueError(f"model.zip is at step {model.num_timesteps}, not {ref.step}")
            want = state.get("buffer_size")
            rb = getattr(model, "replay_buffer", None)
            if want is not None and (rb is None or int(rb.size()) != int(want)):
                got = None if rb is None else int(rb.size())
                raise ValueError(f"replay buffer holds {got} transitions, not {want}")
        except CheckpointMismatch as exc:
            raise CheckpointMismatch(
                f"checkpoint {ref.path} cannot resume this run: {exc}. It is whole and was "
                f"left in place: resume with the settings that wrote it, or train into a "
                f"new folder") from exc
        except DAMAGE as exc:
            log(f"checkpoint {ref.path} is damaged ({exc}); falling back to an older one")
            if not ref.legacy:
                dest = folder / "damaged" / f"{ref.path.name}-{time.strftime('%Y%m%d-%H%M%S')}"
                dest.parent.mkdir(parents=True, exist_ok=True)
                ref.path.rename(dest)
            continue
        return model, state
    return None
