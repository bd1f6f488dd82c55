import json
import re
import shutil

import pytest

from visreward.errors import ConfigError
from visreward.study import load_config, parse_config
from visreward.study.config import PRESETS

from .conftest import cli, mtimes


def test_presets_load():
    quick = load_config("quick")
    assert quick.tasks == ("pendulum",) and len(quick.rewards) == 4
    paper = load_config("paper")
    assert len(paper.tasks) * len(paper.algorithms) * len(paper.rewards) * len(paper.seeds) == 320
    assert paper.steps["pendulum"] == 2_000_000 and paper.eval_episodes == 1000
    reduced = load_config("reduced")
    assert (len(reduced.tasks), len(reduced.algorithms), len(reduced.rewards)) == (4, 4, 4)
    assert reduced.seeds == (0, 1)
    fetch = load_config("robot-fetch")
    assert fetch.demo_ratio == (0.5, 0.0) and fetch.tasks == ("fetch-reach-goal",)
    robot = load_config("robot")
    assert robot.refine == ("off", "vice", "query") and robot.tasks == ("fetch-reach", "reacher")
    for name in PRESETS:  # every shipped preset validates
        assert load_config(name).name == name


def test_a_dotted_override_sets_one_nested_entry():
    base = load_config("robot-pusher-v2")
    cfg = load_config("robot-pusher-v2", {"overrides.sac.gamma": 0.98, "seeds": [5]})
    assert cfg.overrides["sac"] == {**base.overrides["sac"], "gamma": 0.98}
    assert cfg.seeds == (5,) and cfg.steps == base.steps
    new = load_config("quick", {"overrides.td3.tau": 0.01})  # a mapping that was not there
    assert new.overrides["td3"] == {"tau": 0.01}
    with pytest.raises(ConfigError, match=re.escape("'name.x': name is 'quick', not a mapping")):
        load_config("quick", {"name.x": 1})
    with pytest.raises(ConfigError, match=re.escape("'overrides..gamma' has an empty part")):
        load_config("quick", {"overrides..gamma": 1})
    with pytest.raises(ConfigError, match=r"overrides\['sac'\]: .*'gama'"):
        load_config("robot-pusher-v2", {"overrides.sac.gama": 0.98})  # checked as any entry


def test_config_errors_name_every_bad_value(tmp_path):
    bad = {"name": "x", "tasks": ["pendulm"], "algorithms": ["sac", "a2c"], "rewards": ["dense"],
           "seeds": [0], "steps": {"pendulm": -1}, "workrs": 2, "backend": "slurm"}
    with pytest.raises(ConfigError) as err:
        parse_config(bad)
    msg = str(err.value)
    for fragment in ("'pendulm'", "'a2c'", "steps['pendulm'] must be a positive integer",
                     "unknown key 'workrs' (did you mean 'workers'?)", "'slurm'"):
        assert fragment in msg, fragment
    p = tmp_path / "s.yaml"
    p.write_text("tasks: [pendulum\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(str(p))
    with pytest.raises(ConfigError, match="neither a preset"):
        load_config("quik")
    ok = {"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"], "rewards": ["dense"],
          "seeds": [0], "steps": {"pendulum": 10}}
    with pytest.raises(ConfigError) as err:
        parse_config({**ok, "classifiers": ["tcnn"], "reward_classifiers": ["tcnn", "cnn"]})
    assert "reward_classifiers: 'cnn' is not trained" in str(err.value)
    with pytest.raises(ConfigError, match="did you mean 'reward_classifiers'"):
        parse_config({**ok, "reward_classifier": "tcnn"})


def test_reward_classifiers_are_a_grid_axis_of_visual_runs(tmp_path):
    from visreward.study.runner import run_specs
    from visreward.study.store import Store

    cfg = parse_config({"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"],
                        "rewards": ["dense", "visual-dense"], "seeds": [0, 1],
                        "steps": {"pendulum": 10}, "classifiers": ["cnn", "tcnn"],
                        "reward_classifiers": ["tcnn", "cnn"]})
    slugs = [s.slug for s in run_specs(cfg, Store(tmp_path))]
    assert slugs == ["pendulum/sac/dense/seed0", "pendulum/sac/dense/seed1",
                     "pendulum/sac/visual-dense@tcnn/seed0", "pendulum/sac/visual-dense@tcnn/seed1",
                     "pendulum/sac/visual-dense@cnn/seed0", "pendulum/sac/visual-dense@cnn/seed1"]


def test_quick_preset_end_to_end_via_cli(tmp_path, tiny_overrides):
    out = tmp_path / "quick"
    r = cli("study", "run", "quick", "--out", str(out), "--workers", "2", *tiny_overrides)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = (out / "report.md").read_text()
    for heading in ("Table 2", "Table 3", "Table 4", "Table 5", "Statistics", "Reward health"):
        assert heading in report
    assert (out / "curves.png").exists() and (out / "tables" / "table4.tex").exists()
    rows = (out / "results.csv").read_text().strip().splitlines()
    assert len(rows) == 5  # header + 4 rewards
    before = mtimes(out)
    assert len(before) == 4
    r2 = cli("study", "run", "quick", "--out", str(out), *tiny_overrides)
    assert r2.returncode == 0, r2.stderr[-3000:]
    assert "up to date, skipped" in r2.stdout and "agents:" not in r2.stdout
    assert mtimes(out) == before
    st = cli("study", "status", str(out))
    assert "4 done" in st.stdout
    # a result outside the grid (a run stored under an older slug) stays out of the report
    old = out / "runs" / "pendulum" / "sac" / "visual-dense" / "seed0"
    old.mkdir(parents=True)
    shutil.copy(next((out / "runs").glob("pendulum/sac/visual-dense@*/seed0/result.json")), old)
    rep = cli("study", "report", str(out))
    assert rep.returncode == 0, rep.stderr[-3000:]
    assert len((out / "results.csv").read_text().strip().splitlines()) == 5
    shutil.rmtree(old.parent)
    # a changed evaluation budget makes every stored result stale: all four are redone
    r3 = cli("study", "run", "quick", "--out", str(out), *tiny_overrides,
             "--override", "eval_episodes=3")
    assert r3.returncode == 0, r3.stderr[-3000:]
    assert r3.stdout.count("rerunning it") == 4
    assert all(json.loads(p.read_text())["eval"]["episodes"] == 3
               for p in (out / "runs").glob("**/result.json"))


def test_failing_run_is_recorded_and_others_go_on(tmp_path, tiny_overrides):
    out = tmp_path / "f"
    # an unknown hyperparameter is refused before any work
    r = cli("study", "run", "quick", "--out", str(out), *tiny_overrides,
            "--override", "overrides={sac: {learning_starts: 50, not_a_sac_option: 1}}")
    assert r.returncode == 2 and "not_a_sac_option" in r.stderr and not out.exists()
    # a bad value only the policy's constructor sees fails the runs, which are recorded
    r = cli("study", "run", "quick", "--out", str(out), *tiny_overrides,
            "--override", "rewards=[dense, sparse]",
            "--override", "overrides={sac: {learning_starts: 50, "
                          "policy_kwargs: {not_a_policy_option: 1}}}")
    assert r.returncode == 2
    assert "2 run(s) failed" in r.stderr
    failed = json.loads((out / "runs/pendulum/sac/dense/seed0/failed.json").read_text())
    assert "not_a_policy_option" in failed["traceback"]


def test_added_runspec_fields_keep_stored_digests(tmp_path):
    """A field added to RunSpec later (``tag``) leaves the digests of runs stored before it
    unchanged while it holds its default, so they are not redone as stale."""
    import hashlib
    from dataclasses import replace

    from visreward.agents import RunSpec
    from visreward.study.store import Store

    spec = RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=10)
    # listed here, not read from RunSpec, so that a field added without joining
    # ADDED_FIELDS (and so changing every stored digest) fails this test
    added = ("tag", "engine", "refine", "refine_every", "queries", "demos", "refine_options",
             "demo_ratio", "demo_kinds", "demo_episodes", "control")
    assert added == RunSpec.ADDED_FIELDS
    before = {k: v for k, v in spec.to_dict().items() if k not in added}
    key = json.dumps([before, 5, ""], sort_keys=True, default=str)
    legacy = Store(tmp_path).run_digest(spec, 5, resolved=False)
    assert legacy == hashlib.sha256(key.encode()).hexdigest()[:16]
    assert Store(tmp_path).run_digest(replace(spec, tag="x"), 5, resolved=False) != legacy
    vd = replace(spec, reward="visual-dense", classifier="c.pt")
    assert (Store(tmp_path).run_digest(replace(vd, refine="vice"), 5, resolved=False)
            != Store(tmp_path).run_digest(vd, 5, resolved=False))


def test_the_run_digest_covers_the_resolved_hyperparameters(tmp_path, monkeypatch):
    """An edit of a packaged hyperparameter entry changes the digest of the runs that use
    it; results stored before the digest covered them count as done only while their
    config.json records today's hyperparameters."""
    from visreward.agents import RunSpec, algos
    from visreward.study.store import Store

    store = Store(tmp_path)
    spec = RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=10)
    digest = store.run_digest(spec, 5)
    real = algos.hyperparams

    def edited(algo, task, overrides=None, **kw):
        return {**real(algo, task, overrides, **kw), "learning_rate": 0.123}

    monkeypatch.setattr(algos, "hyperparams", edited)
    assert store.run_digest(spec, 5) != digest
    monkeypatch.setattr(algos, "hyperparams", real)
    d = store.run_dir(spec.slug)
    d.mkdir(parents=True)
    legacy = {"spec": spec.to_dict(), "digest": store.run_digest(spec, 5, resolved=False)}
    (d / "result.json").write_text(json.dumps(legacy))
    (d / "config.json").write_text(json.dumps({"spec": spec.to_dict(),
                                               "hyperparams": real("sac", "pendulum")}))
    assert store.run_state(spec, 5)[0] == "done"
    (d / "config.json").write_text(json.dumps({"spec": spec.to_dict(),
                                               "hyperparams": edited("sac", "pendulum")}))
    assert store.run_state(spec, 5)[0] == "stale"


def test_a_moved_study_keeps_its_finished_visual_runs(tmp_path):
    """The run digest names the classifier by file name and config hash, not by path: a
    study folder that moves, or is named from another directory, redoes no visual run, and
    its interrupted runs resume.
    Results stored when the digest hashed the path as given still count as done, and a
    result whose spec no longer matches is still stale."""
    from dataclasses import replace

    from visreward.agents import RunSpec, hyperparams
    from visreward.study.store import Store

    def visual_run(root):
        clf = root / "classifiers" / "pendulum-tcnn.pt"
        return RunSpec(task="pendulum", algo="sac", reward="visual-dense", seed=0, steps=10,
                       classifier=str(clf), tag="tcnn")

    old, new = tmp_path / "old", tmp_path / "moved"
    (old / "classifiers").mkdir(parents=True)
    (old / "classifiers" / "pendulum-tcnn.pt").write_bytes(b"weights")
    Store.stamp(old / "classifiers" / "pendulum-tcnn.pt", "clf-config-hash")
    for seed, legacy in ((0, True), (1, False)):
        spec = replace(visual_run(old), seed=seed)
        if legacy:  # stored when the digest hashed the path as given (and no hyperparameters)
            digest = Store(old).run_digest(spec, 5, classifier_as=spec.classifier,
                                           resolved=False)
        else:
            digest = Store(old).run_digest(spec, 5)
        d = Store(old).run_dir(spec.slug)
        d.mkdir(parents=True)
        (d / "result.json").write_text(json.dumps({"spec": spec.to_dict(), "digest": digest}))
        (d / "config.json").write_text(json.dumps(
            {"spec": spec.to_dict(), "hyperparams": hyperparams("sac", "pendulum")}))
        assert Store(old).run_state(spec, 5)[0] == "done"
    started = replace(visual_run(old), seed=2)  # interrupted: files but no result
    d = Store(old).run_dir(started.slug)
    d.mkdir(parents=True)
    (d / "config.json").write_text(json.dumps(
        {"spec": started.to_dict(), "hyperparams": hyperparams("sac", "pendulum")}))
    old.rename(new)
    assert Store(new).run_state(replace(visual_run(new), seed=2), 5)[0] == "started"
    for seed in (0, 1):
        spec = replace(visual_run(new), seed=seed)
        assert Store(new).run_state(spec, 5)[0] == "done"
        assert Store(new).run_state(replace(spec, steps=20), 5)[0] == "stale"
    Store.stamp(new / "classifiers" / "pendulum-tcnn.pt", "retrained")
    assert Store(new).run_state(visual_run(new), 5)[0] == "stale"


def test_demos_wander_joins_the_demo_digest_only_when_used():
    """A study without wander negatives (or slow-expert episodes) keeps its demo digests
    (so its demos, classifiers and runs are not redone); with them the training demos'
    digest changes."""
    from visreward.study.runner import _demo_digests

    ok = {"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"], "rewards": ["dense"],
          "seeds": [0], "steps": {"pendulum": 10}, "demos_random": 2}
    before = dict(_demo_digests(parse_config(ok), "pendulum"))
    assert before["train"] == "pendulum:train:10:0:random2:noisy0"
    after = dict(_demo_digests(parse_config({**ok, "demos_wander": 3}), "pendulum"))
    assert after["train"] == "pendulum:train:10:0:random2:noisy0:wander3"
    assert after["test"] == before["test"]
    with pytest.raises(ConfigError, match="demos_wander must be an integer >= 0, got -1"):
        parse_config({**ok, "demos_wander": -1})
    slow = dict(_demo_digests(parse_config({**ok, "demos_wander": 3, "demos_slow": 4}),
                              "pendulum"))
    assert slow["train"] == "pendulum:train:10:0:random2:noisy0:wander3:slow4"
    assert slow["test"] == before["test"]
    with pytest.raises(ConfigError, match="demos_slow must be an integer >= 0, got -2"):
        parse_config({**ok, "demos_slow": -2})


def test_expert_options_join_both_demo_digests_only_when_given():
    """A study that holds an expert to options records its demos again (both splits'
    digests change); one without keeps its digests; options the expert does not take, or
    for a task the study lacks, are refused by the config."""
    from visreward.study.runner import _demo_digests

    ok = {"name": "x", "tasks": ["pusher"], "algorithms": ["sac"], "rewards": ["dense"],
          "seeds": [0], "steps": {"pusher": 10}}
    before = dict(_demo_digests(parse_config(ok), "pusher"))
    assert before == dict(_demo_digests(parse_config({**ok, "expert_options": {}}), "pusher"))
    held = parse_config({**ok, "expert_options": {"pusher": {"corner": 1}}})
    after = dict(_demo_digests(held, "pusher"))
    for split in ("train", "test"):
        assert after[split] == before[split] + ':expert{"corner": 1}'
    with pytest.raises(ConfigError, match=r"expert_options: 'reacher' is not one of tasks "
                                          r"\['pusher'\]"):
        parse_config({**ok, "expert_options": {"reacher": {}}})
    with pytest.raises(ConfigError, match="corner must be None, 1 or -1, got 3"):
        parse_config({**ok, "expert_options": {"pusher": {"corner": 3}}})


def test_a_refining_runs_digest_covers_the_refine_settings(tmp_path, monkeypatch):
    """Runs refined under other settings (e.g. the old mixup + label smoothing default) are
    not taken for today's; a run that does not refine is untouched by them."""
    from dataclasses import dataclass, replace

    import visreward.refine
    from visreward.agents import RunSpec
    from visreward.study.store import Store

    store = Store(tmp_path)
    dense = RunSpec(task="pendulum", algo="sac", reward="dense", seed=0, steps=10)
    vice = replace(dense, reward="visual-dense", classifier="c.pt", refine="vice")
    before = store.run_digest(vice, 5), store.run_digest(dense, 5)
    assert store.run_digest(replace(vice, refine_options={"updates": 200}), 5) != before[0]

    @dataclass(frozen=True)
    class OldDefaults(visreward.refine.RefineSettings):
        mixup: float = 1.0
        label_smoothing: float = 0.1

    monkeypatch.setattr(visreward.refine, "RefineSettings", OldDefaults)
    assert store.run_digest(vice, 5) != before[0]
    assert store.run_digest(dense, 5) == before[1]


def test_a_bad_vec_env_or_demo_ratio_is_refused_when_the_config_is_loaded():
    """Found in issue 26's review: ``vec_env`` was checked only when a run started, so a
    study config with a bad one loaded and then failed in every run."""
    ok = {"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"], "rewards": ["dense"],
          "seeds": [0], "steps": {"pendulum": 10}}
    with pytest.raises(ConfigError, match="overrides\\['sac'\\]: vec_env must be one of"):
        parse_config({**ok, "overrides": {"sac": {"vec_env": "threads"}}})
    with pytest.raises(ConfigError, match="demo_ratio must be a number in \\[0, 1\\)"):
        parse_config({**ok, "demo_ratio": [0, 1.5]})
    assert parse_config({**ok, "demo_ratio": 0.5}).demo_ratio == (0.5,)


def test_vice_runs_keep_their_digests_when_queries_changes(tmp_path):
    """Found in issue 26's review: ``queries`` was hashed into vice runs, which ask for no
    labels, so a study that changed it redid them. Only query runs carry it now, and a
    RunSpec refuses a value it would ignore."""
    from visreward.agents import RunSpec
    from visreward.study.runner import run_specs
    from visreward.study.store import Store

    cfg = {"name": "x", "tasks": ["pendulum"], "algorithms": ["sac"],
           "rewards": ["visual-dense"], "seeds": [0], "steps": {"pendulum": 10},
           "classifiers": ["tcnn"], "refine": ["off", "vice", "query"]}
    store = Store(tmp_path)

    def digests(queries):
        specs = run_specs(parse_config({**cfg, "queries": queries}), store)
        return {s.refine: store.run_digest(s, 1, resolved=False) for s in specs}

    a, b = digests(50), digests(60)
    assert a["vice"] == b["vice"] and a["off"] == b["off"] and a["query"] != b["query"]
    base = dict(task="pendulum", algo="sac", reward="visual-dense", seed=0, steps=10,
                classifier="c.pt")
    with pytest.raises(ConfigError, match="queries 50 is the label budget of refine 'query'"):
        RunSpec(**base, refine="vice", queries=50)
    with pytest.raises(ConfigError, match="refine_every 100 is for a refining run"):
        RunSpec(**base, refine_every=100)


def test_demo_ratio_is_an_axis_of_the_off_policy_runs_of_the_demo_rewards(tmp_path):
    from visreward.study.runner import run_specs
    from visreward.study.store import Store

    cfg = parse_config({"name": "x", "tasks": ["pendulum"], "algorithms": ["sac", "ppo"],
                        "rewards": ["dense", "sparse"], "seeds": [0], "steps": {"pendulum": 10},
                        "demo_ratio": [0.5, 0], "demo_rewards": ["sparse"]})
    slugs = [s.slug for s in run_specs(cfg, Store(tmp_path))]
    assert slugs == ["pendulum/sac/dense/seed0", "pendulum/sac/sparse+demos0.5/seed0",
                     "pendulum/sac/sparse/seed0", "pendulum/ppo/dense/seed0",
                     "pendulum/ppo/sparse/seed0"]
    with pytest.raises(ConfigError, match="demo_rewards: 'visual-dense' is not one of rewards"):
        parse_config({**cfg.to_dict(), "demo_rewards": ["visual-dense"]})


def test_controls_stand_beside_every_demonstration_run(tmp_path):
    """controls: a constant and a bc-only run per task x algorithm x ratio > 0 x seed
    (off-policy only), a no-demo-batch twin of each reward run at ratio > 0; the learner's
    demo_episodes in every demonstration run's slug."""
    from visreward.study.runner import run_specs
    from visreward.study.store import Store

    ok = {"name": "x", "tasks": ["pendulum"], "algorithms": ["sac", "ppo"],
          "rewards": ["sparse"], "seeds": [0], "steps": {"pendulum": 10},
          "demo_ratio": [0.5, 0], "demo_episodes": 2,
          "controls": ["constant", "bc-only", "no-demo-batch"]}
    specs = run_specs(parse_config(ok), Store(tmp_path))
    assert [s.slug for s in specs] == [
        "pendulum/sac/sparse+demos0.5x2/seed0",
        "pendulum/sac/sparse+demos0.5x2+no-demo-batch/seed0",
        "pendulum/sac/sparse/seed0",
        "pendulum/sac/constant+demos0.5x2/seed0",
        "pendulum/sac/bc-only+demos0.5x2/seed0",
        "pendulum/ppo/sparse/seed0"]
    two = run_specs(parse_config({**ok, "rewards": ["sparse", "dense"],
                                  "control_rewards": ["dense"]}), Store(tmp_path))
    assert [s.slug for s in two if s.control == "no-demo-batch"] == [
        "pendulum/sac/dense+demos0.5x2+no-demo-batch/seed0"]
    alone = parse_config({**ok, "rewards": [], "classifiers": []})
    assert [s.slug for s in run_specs(alone, Store(tmp_path))] == [
        "pendulum/sac/constant+demos0.5x2/seed0", "pendulum/sac/bc-only+demos0.5x2/seed0"]
    with pytest.raises(ConfigError, match="rewards must be a non-empty list"):
        parse_config({**ok, "rewards": [], "controls": []})
    with pytest.raises(ConfigError, match="classifiers must be a non-empty list"):
        parse_config({**ok, "rewards": ["visual-sparse"], "classifiers": []})
    bc = specs[4]
    assert bc.steps == 0 and bc.control == "bc-only" and bc.reward == "constant"
    assert specs[3].steps == 10 and specs[3].control == ""
    # a study's BC overrides stay with the runs that have a BC term (constant too: the
    # same recipe), and leave out the runs without one, which would refuse them
    bc_over = {**ok, "engine": "sbx",
               "overrides": {"sac": {"bc_weight": 5, "learning_starts": 0}}}
    for s in run_specs(parse_config(bc_over), Store(tmp_path)):
        if s.algo == "sac" and s.demo_ratio:
            assert s.overrides.get("bc_weight") == (None if s.control else 5), s.slug
            assert s.overrides["learning_starts"] == 0
            s.hyperparams()  # none refuses its overrides
    for bad, message in (({"demo_ratio": [0]}, "needs a ratio > 0"),
                         ({"controls": ["bogus"]}, "are not controls; allowed: constant"),
                         ({"rewards": ["sparse", "constant"]}, "both a reward and a control"),
                         ({"demo_episodes": 0}, "demo_episodes must be an integer >= 1"),
                         ({"control_rewards": ["dense"]}, "'dense' is not one of rewards"),
                         ({"controls": ["constant"], "control_rewards": ["sparse"]},
                          "which controls does not list")):
        with pytest.raises(ConfigError, match=message):
            parse_config({**ok, **bad})
