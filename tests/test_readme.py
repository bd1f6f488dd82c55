"""The README and the user docs cannot drift from the code: every ``visreward`` command in
the ```bash blocks of README.md, then docs/guide.md, then docs/own_robot.md runs here, in
that order, at tiny budgets: the first through the installed entry point, the rest through
the CLI in this process. (```console, ```sh and indented blocks are not run: the results
pages' records of full-budget runs use them.)

The commands share one working folder and make one list, so a later command finds what an
earlier one wrote, on the same page or an earlier one (demos -> classifier -> agent ->
evaluation, the ``quick`` study's classifier that the agent examples read, the README's
tuning that the guide's ``tune --show`` reads). Only budgets are rewritten (steps, episodes,
epochs, evaluation and checkpoint intervals, network and batch sizes, a validation's seeds
to its first, and a study's or a tuning's engine: its tiny runs train on SB3); every other
word runs as the page has it.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import cli_in_process

# the second tier of scripts/test.sh; one xdist worker runs the commands, in order
pytestmark = [pytest.mark.e2e, pytest.mark.xdist_group("readme")]

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = (README, ROOT / "docs" / "guide.md", ROOT / "docs" / "own_robot.md")  # run in order
# The pages held 13 + 26 + 8 = 47 visreward commands when these counts were last raised; a
# page that loses its commands (or a block that stops being ```bash) fails the first test.
MIN_COMMANDS = 45
MIN_PER_PAGE = {"README.md": 12, "guide.md": 24, "own_robot.md": 7}
TIMEOUT_S = 600
TAIL = 4000

# Tiny hyperparameters per algorithm; a key the README's command sets itself is kept as written.
OFF_POLICY = {"learning_starts": 50, "batch_size": 32, "buffer_size": 2000,
              "policy_kwargs": {"net_arch": [16]}}
TINY_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "sac": OFF_POLICY, "td3": OFF_POLICY, "ddpg": OFF_POLICY,
    "ppo": {"n_envs": 1, "n_steps": 64, "batch_size": 32, "n_epochs": 1,
            "policy_kwargs": {"net_arch": [16]}},
}
EVAL_EVERY = 100  # train: --eval-every / --checkpoint-every; study: curve_every, ...
DEMO_EPISODES = 2  # demos collect, demos_train / demos_test: a classifier holds one out
TEST_EPISODES = 1  # evaluate, study eval_episodes


def tiny_steps(n: int) -> int:
    """A 200th of the README's budget, at least 100 steps: proportions are kept, so a
    ``--resume`` to a larger budget still trains on from the checkpoint."""
    return max(EVAL_EVERY, n // 200)


# -- finding the commands -------------------------------------------------------------------
def readme_commands(text: str) -> list[list[str]]:
    """The argument lists (after ``visreward``) of every visreward command in the ```bash
    blocks of ``text``, in order. ``\\`` continuations are joined, ``# comments`` dropped, and
    of ``a && b`` only the last command counts (``bash scripts/setup.sh && visreward ...``)."""
    commands: list[list[str]] = []
    for block in re.findall(r"^```bash[ \t]*\n(.*?)^```", text, re.M | re.S):
        for line in re.sub(r"\\\n", " ", block).splitlines():
            words = shlex.split(line, comments=True)
            while "&&" in words:
                words = words[words.index("&&") + 1:]
            if words and Path(words[0]).name == "visreward":
                commands.append(words[1:])
    return commands


def yaml_flow(value: Any) -> str:
    """``value`` as one-line YAML, the form of the CLI's key=value overrides."""
    import yaml

    text = yaml.safe_dump(value, default_flow_style=True, width=10**6).strip()
    return text.removesuffix("...").strip()  # a scalar's document end marker


# -- rewriting budgets ----------------------------------------------------------------------
def _set_option(args: list[str], flag: str, new: Callable[[str], str],
                default: str | None = None) -> list[str]:
    """Replace the value of ``flag`` (``--flag V`` or ``--flag=V``) by ``new(V)``; when it is
    absent and ``default`` is given, add ``flag default`` right after the subcommand."""
    out = list(args)
    for i, word in enumerate(out):
        if word == flag and i + 1 < len(out):
            out[i + 1] = new(out[i + 1])
            return out
        if word.startswith(flag + "="):
            out[i] = f"{flag}={new(word.split('=', 1)[1])}"
            return out
    if default is not None:
        out[1:1] = [flag, default]  # options go before any positional key=value
    return out


def _add_key_values(args: list[str], items: dict[str, Any], flags: set[str]) -> list[str]:
    """Add ``key=value`` positionals for the keys the command does not set, right after its
    own (argparse takes one run of them), or at the end. ``flags`` take no value."""
    last, given = None, set()
    for i, word in enumerate(args):
        prev = args[i - 1] if i else ""
        if re.match(r"^\w+=", word) and (not prev.startswith("-") or prev in flags):
            last = i
            given.add(word.split("=", 1)[0])
    extra = [f"{k}={yaml_flow(v) if isinstance(v, dict | list) else v}"
             for k, v in items.items() if k not in given]
    at = len(args) if last is None else last + 1
    return [*args[:at], *extra, *args[at:]]


def _study_overrides(config: str, cwd: Path) -> list[str]:
    """``--override``s that shrink the study ``config`` (a preset or a YAML file) to a few
    seconds per run, on SB3, while keeping its grid and its reward classifiers (whose
    checkpoints the README's ``train --classifier studies/...`` reads)."""
    from visreward.study import load_config

    path = cwd / config
    cfg = load_config(str(path) if path.is_file() else config)
    algo_overrides = {a: {**cfg.overrides.get(a, {}), **TINY_HYPERPARAMS.get(a, {})}
                      for a in cfg.algorithms}
    tiny = {
        "classifiers": list(cfg.reward_classifiers),  # the ones the runs (and README) read
        "steps": {t: tiny_steps(n) for t, n in cfg.steps.items()},
        "eval_episodes": TEST_EPISODES, "curve_every": EVAL_EVERY, "curve_episodes": 1,
        "checkpoint_every": EVAL_EVERY, "demos_train": DEMO_EPISODES,
        "demos_test": DEMO_EPISODES,
        "demos_random": min(cfg.demos_random, 1), "demos_noisy": min(cfg.demos_noisy, 1),
        "classifier_train": {**cfg.classifier_train, "epochs": 1},
        "overrides": algo_overrides,
        "engine": "sb3",  # tiny runs pay no JAX import or compile (quick.yaml says sbx)
    }
    current = cfg.to_dict()
    out: list[str] = []
    for key, value in tiny.items():
        if value != current[key]:
            out += ["--override", f"{key}={yaml_flow(value)}"]
    return out


GLOBAL_OPTIONS = ("--plugin",)  # options of `visreward` itself, before the subcommand


def tiny(args: list[str], cwd: Path) -> list[str]:
    """``args`` with its budgets made tiny; nothing else changes (global options such as
    ``--plugin X`` stay in front)."""
    head: list[str] = []
    while len(args) >= 2 and args[0] in GLOBAL_OPTIONS:
        head, args = [*head, *args[:2]], args[2:]
    if head:
        from visreward.plugins import load_plugins

        plugins = [str(cwd / v) if v.endswith(".py") else v for v in head[1::2]]
        load_plugins(plugins, source="README")  # so this process can read the config too
    return [*head, *_tiny(args, cwd)]


def _tiny(args: list[str], cwd: Path) -> list[str]:
    cmd = tuple(args[:2])
    if args[:1] == ["train"]:
        steps = lambda v: str(tiny_steps(int(v)))  # noqa: E731
        args = _set_option(args, "--steps", steps)
        args = _set_option(args, "--refine-every", steps)  # rounds keep their proportion
        args = _set_option(args, "--eval-every", lambda v: str(EVAL_EVERY), str(EVAL_EVERY))
        args = _set_option(args, "--eval-episodes", lambda v: "1", "1")
        args = _set_option(args, "--checkpoint-every", lambda v: str(EVAL_EVERY),
                           str(EVAL_EVERY))
        algo = args[args.index("--algo") + 1] if "--algo" in args else ""
        return _add_key_values(args, TINY_HYPERPARAMS.get(algo, {}), {"--resume", "--quiet"})
    if args[:1] == ["tune"] and "--validate" in args:
        args = _set_option(args, "--seeds", lambda v: v.split(",")[0])  # one seed of them
        return _set_option(args, "--episodes", lambda v: "1", "1")
    if args[:1] == ["tune"] and "--show" not in args:
        args = _set_option(args, "--steps", lambda v: str(tiny_steps(int(v))))
        args = _set_option(args, "--eval-every", lambda v: str(EVAL_EVERY), str(EVAL_EVERY))
        args = _set_option(args, "--eval-episodes", lambda v: "1", "1")
        args = _set_option(args, "--engine", lambda v: "sb3")  # no JAX compile per trial
        return _set_option(args, "--trials", lambda v: "1")
    if args[:1] == ["evaluate"]:
        n = str(TEST_EPISODES)
        return _set_option(args, "--episodes", lambda v: n, n)
    if cmd == ("demos", "collect"):
        n = str(DEMO_EPISODES)
        sub = _set_option(args[1:], "--episodes", lambda v: n, n)
        for flag in ("--random", "--noisy"):
            sub = _set_option(sub, flag, lambda v: str(min(int(v), 1)))
        return ["demos", *sub]
    if cmd == ("classifier", "train"):
        return ["classifier", *_add_key_values(args[1:], {"epochs": 1}, set())]
    if cmd == ("study", "run") and len(args) > 2:
        return [*args, *_study_overrides(args[2], cwd)]
    return args


# -- running them ---------------------------------------------------------------------------
PAGE_COMMANDS = {page.name: readme_commands(page.read_text()) for page in PAGES}
COMMANDS = [c for page in PAGES for c in PAGE_COMMANDS[page.name]]
FAILED: list[str] = []


def _id(i: int, args: list[str]) -> str:
    words = [w for w in args if not w.startswith("-")][:2]
    return f"{i:02d}-" + "-".join(re.sub(r"\W+", "", w) for w in words)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The README's commands run from a checkout's root: ``examples/`` and
    ``benchmarks/spaces/`` are there, and so is
    what a user of "Your own robot" brings (recordings, a test set's labels, and the labels
    file the labelling page saves, which a person makes by hand)."""
    import json
    import shutil

    from tests.demos.recordings import square_frames, write_video

    root = tmp_path_factory.mktemp("readme")
    shutil.copytree(README.parent / "examples", root / "examples")
    # search spaces the README's tune commands name (benchmarks/spaces/*.yaml)
    shutil.copytree(README.parent / "benchmarks" / "spaces", root / "benchmarks" / "spaces")
    firsts = {"grasp_01": 6, "grasp_02": 4, "grasp_03": None}
    for folder in ("recordings", "test-recordings"):
        (root / folder).mkdir()
        for name, first in firsts.items():  # 200x150: the README imports with --fit
            write_video(root / folder / f"{name}.mp4",
                        square_frames(12, width=200, height=150, first_success=first))
    labels = {"format": "visreward-labels", "version": 1,
              "episodes": {n: {"first_success": k} for n, k in firsts.items()}}
    for name in ("labels.json", "test-labels.json", "my-grasp-raw-labels.json"):
        (root / name).write_text(json.dumps(labels))
    return root


def test_readme_commands_found() -> None:
    assert len(COMMANDS) >= MIN_COMMANDS, (
        f"found {len(COMMANDS)} visreward commands in the bash blocks of "
        f"{[str(p) for p in PAGES]}, expected at least {MIN_COMMANDS}: {COMMANDS}")
    for name, least in MIN_PER_PAGE.items():
        found = len(PAGE_COMMANDS[name])
        assert found >= least, (
            f"found {found} visreward commands in {name}'s bash blocks, expected at least "
            f"{least}: {PAGE_COMMANDS[name]}")
    runs = [c[:2] for c in COMMANDS]
    for stage in (["study", "run"], ["demos", "collect"], ["classifier", "train"]):
        assert stage in runs, f"no `visreward {' '.join(stage)}` among {runs}"
    for first in ("train", "evaluate"):
        assert any(c[:1] == [first] for c in COMMANDS), f"no `visreward {first}` in {runs}"


def test_parser_and_rewriting(tmp_path: Path) -> None:
    text = "\n".join([
        "```bash", "bash scripts/setup.sh && .venv/bin/visreward study run quick",
        "bash scripts/setup.sh && bash scripts/test.sh",
        ".venv/bin/visreward demos show d.h5   # -> d.png",
        "visreward train --task pendulum --algo sac \\",
        '    --steps 20000 --out r lr=1 "policy_kwargs={net_arch: [64]}" --resume',
        "```", "```python", "visreward.tasks", "```",
        "```bash", ".venv/bin/visreward evaluate r", "```"])
    cmds = readme_commands(text)
    assert cmds == [
        ["study", "run", "quick"], ["demos", "show", "d.h5"],
        ["train", "--task", "pendulum", "--algo", "sac", "--steps", "20000", "--out", "r",
         "lr=1", "policy_kwargs={net_arch: [64]}", "--resume"],
        ["evaluate", "r"]]
    t = tiny(cmds[2], tmp_path)
    assert t[t.index("--steps") + 1] == "100" and t[-1] == "--resume"
    assert "policy_kwargs={net_arch: [64]}" in t and "learning_starts=50" in t
    assert not any(w.startswith("policy_kwargs={net_arch: [16]") for w in t)
    assert tiny(cmds[3], tmp_path) == ["evaluate", "--episodes", "1", "r"]
    assert tiny(cmds[1], tmp_path) == cmds[1]
    tuned = tiny(["tune", "--task", "fetch-reach", "--algo", "sac", "--trials", "12", "--steps",
                  "20000", "--engine", "sbx", "--out", "T"], tmp_path)
    assert tuned == ["tune", "--eval-episodes", "1", "--eval-every", "100", "--task",
                     "fetch-reach", "--algo", "sac", "--trials", "1", "--steps", "100",
                     "--engine", "sb3", "--out", "T"]
    assert tiny(["tune", "--validate", "T", "--seeds", "1,2,3", "--workers", "2"], tmp_path) == [
        "tune", "--episodes", "1", "--validate", "T", "--seeds", "1", "--workers", "2"]


def _subprocess(args: list[str], cwd: Path) -> tuple[int, str, str]:
    """``visreward ARGS`` through the installed entry point, as a user types it."""
    exe = Path(sys.executable).parent / "visreward"
    if not exe.exists():
        pytest.fail(f"no installed entry point at {exe}; run `pip install -e .`")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.setdefault("MUJOCO_GL", "egl")
    try:
        proc = subprocess.run([str(exe), *args], cwd=cwd, env=env, capture_output=True,
                              text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired as exc:
        return 124, "", f"timed out after {TIMEOUT_S} s\n{str(exc.stderr)[-TAIL:]}"
    return proc.returncode, proc.stdout, proc.stderr


@pytest.mark.parametrize("i", range(len(COMMANDS)),
                         ids=[_id(i, c) for i, c in enumerate(COMMANDS)])
def test_readme_command(i: int, workdir: Path) -> None:
    """The first command runs through the installed ``visreward`` entry point, the rest
    through the CLI's ``main`` in this process (a subprocess would prove nothing more, and
    each would pay the imports again)."""
    readme_cmd = "visreward " + shlex.join(COMMANDS[i])
    args = tiny(COMMANDS[i], workdir)
    t0 = time.perf_counter()
    code, stdout, stderr = (_subprocess if i == 0 else cli_in_process)(args, workdir)
    print(f"{readme_cmd}\nran as: visreward {shlex.join(args)}\n"
          f"rc {code} in {time.perf_counter() - t0:.1f} s")
    if code != 0:
        earlier = f"\nearlier README commands that failed: {FAILED}" if FAILED else ""
        FAILED.append(readme_cmd)
        pytest.fail(
            f"README command failed (rc {code}): {readme_cmd}\n"
            f"ran as (tiny budgets, cwd {workdir}): visreward {shlex.join(args)}{earlier}\n"
            f"--- stdout tail ---\n{stdout[-TAIL:]}\n"
            f"--- stderr tail ---\n{stderr[-TAIL:]}", pytrace=False)
