"""visreward tune: real Optuna studies of real (tiny) SB3 runs on Pendulum."""

import contextlib
import csv
import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import yaml

from visreward.cli import main
from visreward.errors import ConfigError, UnknownNameError
from visreward.tune import SearchSpace, TuneConfig, tune
from visreward.tune.report import show
from visreward.tune.runner import curve_score, point_value
from visreward.tune.storage import open_study

# learning_starts stays the packaged 1000, so each trial really trains 200 steps
ARGS = ["--task", "pendulum", "--algo", "sac", "--steps", "1200", "--eval-every", "400",
        "--eval-episodes", "1", "--params", "learning_rate,gamma,batch_size",
        "--startup-trials", "2"]


def _states_so_far(folder):
    """The trial states while a tune runs, read from its SQLite file read-only: a reader
    that opened it through Optuna would race the writer to create Optuna's tables (an
    IntegrityError or "table already exists"). None until the tables exist."""
    db = folder / "tune.db"
    if not db.exists():
        return []
    try:
        with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as con:
            return [r[0] for r in con.execute("SELECT state FROM trials ORDER BY number")]
    except sqlite3.OperationalError:  # no tables yet, or the writer holds the lock
        return []


def _running_with_params(folder, n):
    """Whether a trial is running with all ``n`` of its parameters drawn (a trial killed
    between Optuna's ask and its draws has none to try again)."""
    try:
        with contextlib.closing(sqlite3.connect(f"file:{folder / 'tune.db'}?mode=ro",
                                                uri=True)) as con:
            rows = con.execute("SELECT COUNT(p.param_id) FROM trials t LEFT JOIN "
                               "trial_params p ON p.trial_id = t.trial_id WHERE "
                               "t.state = 'RUNNING' GROUP BY t.trial_id").fetchall()
    except sqlite3.OperationalError:
        return False
    return any(r[0] == n for r in rows)


def test_tune_writes_outputs_and_resumes_after_kill(tmp_path):
    out = tmp_path / "tune"
    cmd = [sys.executable, "-m", "visreward.cli", "tune", *ARGS, "--trials", "3",
           "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    deadline, states = time.time() + 600, []
    while time.time() < deadline and proc.poll() is None:  # kill once one trial finished
        states = _states_so_far(out)  # and the next began
        if "COMPLETE" in states and _running_with_params(out, 3):
            break
        time.sleep(0.5)
    assert proc.poll() is None, proc.stdout.read().decode()  # still running: kill it
    assert "COMPLETE" in states, f"no trial finished in time: {states}"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    first = [t for t in open_study(out).get_trials() if t.state.name == "COMPLETE"]
    assert first
    kept = {t.number: (out / t.user_attrs["run_dir"] / "train.json").stat().st_mtime_ns
            for t in first}
    killed = [t.number for t in open_study(out).get_trials() if t.state.name == "RUNNING"]
    assert killed

    assert main(["tune", *ARGS, "--trials", "3", "--out", str(out)]) == 0
    study = open_study(out)
    trials = study.get_trials()
    assert sum(t.state.name in ("COMPLETE", "PRUNED") for t in trials) == 3  # finished
    assert "COMPLETE" in [t.state.name for t in trials]
    for number, mtime in kept.items():  # no finished trial redone
        t = trials[number]
        assert t.state.name == "COMPLETE"
        assert (out / t.user_attrs["run_dir"] / "train.json").stat().st_mtime_ns == mtime
    for number in killed:  # a killed trial is failed, and its parameters tried again
        assert trials[number].state.name == "FAIL"
        again = [t for t in trials if t.number > number and t.params == trials[number].params]
        assert again and again[0].state.name in ("COMPLETE", "PRUNED")
    # the first trial was the packaged entry (every tuned key's packaged value is in range)
    assert trials[0].user_attrs.get("packaged") is True
    cfg0 = json.loads((out / trials[0].user_attrs["run_dir"] / "config.json").read_text())
    assert cfg0["spec"]["overrides"] == {}
    # the outputs
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert list(best) == ["pendulum"]
    text = (out / "best.yaml").read_text()
    assert "Command: visreward tune" in text and "trial" in text
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert len(rows) == len(trials)
    assert {"trial", "state", "objective", "learning_rate", "gamma"} <= set(rows[0])
    assert (out / "history.png").read_bytes()[:4] == b"\x89PNG"
    assert isinstance(json.loads((out / "importance.json").read_text()), dict)
    # the best entry is a valid entry of the packaged format: it trains
    entry = best["pendulum"]
    win = max((t for t in trials if t.state.name == "COMPLETE"), key=lambda t: t.value)
    assert entry.get("learning_rate", 0.001) == pytest.approx(win.params["learning_rate"])
    text = show(out)
    assert "| trial | state |" in text and "best entry" in text and "packaged |" in text
    # a third call finds the tuning done and runs nothing
    n = len(trials)
    assert main(["tune", *ARGS, "--trials", "3", "--out", str(out)]) == 0
    assert len(open_study(out).get_trials()) == n
    # another tuning in the same folder is refused
    with pytest.raises(ConfigError, match="holds another tuning"):
        tune(TuneConfig(task="pendulum", algo="sac", reward="dense", trials=3, steps=900,
                        eval_every=300, eval_episodes=1), out)


def test_pruned_trial_is_recorded_as_pruned(tmp_path, capsys):
    out = tmp_path / "tune"
    # every curve point (objective < 2) is below the threshold: each trial stops at its first
    assert main(["tune", *ARGS, "--trials", "2", "--out", str(out), "--pruner", "threshold=2",
                 "--prune-warmup", "0"]) == 0
    trials = open_study(out).get_trials()
    assert [t.state.name for t in trials] == ["PRUNED", "PRUNED"]
    for t in trials:
        result = json.loads((out / t.user_attrs["run_dir"] / "train.json").read_text())
        assert result["stopped_early"] is True
        assert result["steps"] == 400  # stopped at the first curve point, not the budget
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert [r["state"] for r in rows] == ["pruned", "pruned"]
    assert not (out / "best.yaml").exists()  # no trial completed
    assert "pruned" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["--algo", "sca"], "Did you mean 'sac'"),
    (["--params", "learning_rat"], "unknown search-space key.*'learning_rat'.*learning_rate"),
    (["--trials", "0"], "trials must be an integer >= 1, got 0"),
    (["--pruner", "hyperband"], "unknown pruner 'hyperband'"),
    (["--task", "pendulm"], "Did you mean 'pendulum'"),
])
def test_bad_tune_inputs(tmp_path, capsys, argv, match):
    base = {"--task": "pendulum", "--algo": "sac", "--trials": "2", "--steps": "600"}
    for k, v in zip(argv[::2], argv[1::2], strict=True):
        base[k] = v
    args = [x for kv in base.items() for x in kv]
    if "--params" in argv:
        args += ["--params", argv[argv.index("--params") + 1]]
    assert main(["tune", *args, "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err
    assert not (tmp_path / "t").exists()  # refused before anything was written


def test_search_space_file_checked(tmp_path):
    bad = tmp_path / "space.yaml"
    bad.write_text("lerning_rate: {type: float, low: 1.0e-5, high: 1.0e-3, log: true}\n")
    with pytest.raises(ConfigError, match=r"lerning_rate.*did you mean 'learning_rate'"):
        SearchSpace.load("sac", bad)
    bad.write_text("learning_rate: {type: float, low: 0, high: 1.0e-3, log: true}\n")
    with pytest.raises(ConfigError, match="log-scaled"):
        SearchSpace.load("sac", bad)
    with pytest.raises(UnknownNameError):
        SearchSpace.load("sca")
    for algo in ("ddpg", "td3", "sac", "ppo"):  # the packaged spaces are all valid
        assert SearchSpace.load(algo).dims
    # the space that tuned the packaged Reacher SAC entry (its comment's rebuild command)
    root = Path(__file__).resolve().parents[2]
    reacher = SearchSpace.load("sac", root / "benchmarks" / "spaces" / "reacher-sac.yaml")
    reacher.check("sbx")
    assert {d.name for d in reacher.dims} == {"learning_rate", "batch_size", "gamma", "tau",
                                              "learning_starts", "reward_scale"}


def test_space_applies_net_arch_and_also():
    space = SearchSpace.load("sac", only=["net_arch", "train_freq"])
    full = space.apply({"policy_kwargs": {"log_std_init": -3}},
                       {"net_arch": [64, 64], "train_freq": 4})
    assert full == {"policy_kwargs": {"log_std_init": -3, "net_arch": [64, 64]},
                    "train_freq": 4, "gradient_steps": 4}


def test_objective_one_more_success_outweighs_any_distance():
    episodes = 10
    near_miss = point_value(0.5, 0.0, 0.01, episodes)  # distance 0: the largest tie-break
    one_more = point_value(0.6, 10.0, 0.01, episodes)
    assert one_more > near_miss
    assert point_value(0.5, 0.005, 0.01, episodes) > point_value(0.5, 0.05, 0.01, episodes)
    rows = [{"success_rate": s, "mean_final_measure": f}
            for s, f in ((0.0, 1.0), (0.5, 0.02), (0.7, 0.01))]
    score = curve_score(rows, 2, 0.01, episodes)
    assert score["success"] == pytest.approx(0.6)
    assert score["final_measure"] == pytest.approx(0.015)


def test_optuna_is_the_pinned_version():
    assert optuna.__version__ == "5.1.0"


def test_validate_compares_packaged_and_tuned_on_new_seeds(tmp_path, capsys):
    out = tmp_path / "tune"
    assert main(["tune", *ARGS, "--trials", "1", "--pruner", "none", "--out", str(out)]) == 0
    assert main(["tune", "--validate", str(out), "--seeds", "0"]) == 2  # the tuning's seed
    assert "seed 0 trained every trial" in capsys.readouterr().err
    assert main(["tune", "--validate", str(out), "--seeds", "1", "--steps", "1100",
                 "--episodes", "2"]) == 0
    summary = json.loads((out / "validation.json").read_text())
    assert [(r["arm"], r["seed"]) for r in summary["runs"]] == [("packaged", 1), ("tuned", 1)]
    tuned = json.loads((out / "validation" / "tuned" / "seed1" / "config.json").read_text())
    trial = json.loads((out / "trials" / "trial-0000" / "config.json").read_text())
    assert tuned["hyperparams"] == trial["hyperparams"]  # the trial's, whole
    assert tuned["spec"]["seed"] == 1 and tuned["spec"]["steps"] == 1100
    packaged = json.loads((out / "validation" / "packaged" / "seed1" / "config.json").read_text())
    assert packaged["spec"]["overrides"] == {}
    for arm in ("packaged", "tuned"):
        ev = json.loads((out / "validation" / arm / "seed1" / "eval.json").read_text())
        assert ev["episodes"] == 2
    assert "| packaged |" in (out / "validation.md").read_text()
    assert summary["packaged_hyperparams"] == packaged["hyperparams"]
    assert summary["tuned_hyperparams"] == tuned["hyperparams"]
    capsys.readouterr()
    assert main(["tune", "--compare", str(out)]) == 0
    row = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("| pendulum")]
    rates = {r["arm"]: f"{r['success_rate']:.0%}" for r in summary["runs"]}
    assert row and row[0].startswith("| pendulum | sac | dense | 1100 | " + rates["packaged"])
    gain = 100 * (summary["tuned"]["mean_success"] - summary["packaged"]["mean_success"])
    assert f"| {gain:+.0f} points |" in row[0]
    if gain:  # the better mean is in bold
        best = "tuned" if gain > 0 else "packaged"
        assert f"**{summary[best]['mean_success']:.0%}**" in row[0]
    assert main(["tune", "--compare", str(out / "trials")]) == 2  # not a validated tuning
    assert "has no validation.json" in capsys.readouterr().err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "validation.json").write_text('{"runs": []}')
    assert main(["tune", "--compare", str(tmp_path / "bad")]) == 2
    assert "is not a validation summary" in capsys.readouterr().err
