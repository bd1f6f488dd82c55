import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from visreward.report import gather_results, write_report
from visreward.report.stats import reward_tests
from visreward.report.tables import visual_mask
from visreward.rewards import get_reward

TASKS = ("pendulum", "reacher")
ALGOS = ("ddpg", "td3", "sac", "ppo")
REWARDS = ("dense", "sparse", "visual-dense", "visual-sparse")
SEEDS = (0, 1)


def known_success(task, algo, reward, seed):
    """Deterministic, distinct values so that every pair differs."""
    base = {"dense": 0.9, "sparse": 0.6, "visual-dense": 0.7, "visual-sparse": 0.4}[reward]
    return round(base - 0.05 * ALGOS.index(algo) - 0.1 * TASKS.index(task) - 0.013 * seed
                 - 0.001 * (ALGOS.index(algo) * 2 + seed) * (reward == "sparse"), 4)


@pytest.fixture
def store(tmp_path):
    for t in TASKS:
        for a in ALGOS:
            for r in REWARDS:
                for s in SEEDS:
                    d = tmp_path / "runs" / t / a / r / f"seed{s}"
                    d.mkdir(parents=True)
                    sr = known_success(t, a, r, s)
                    visual = get_reward(r).visual
                    (d / "result.json").write_text(json.dumps({
                        "spec": {"task": t, "algo": a, "reward": r, "seed": s, "steps": 1000,
                                 "classifier": f"x/{t}-tcnn.pt" if visual else None},
                        "train": {"steps": 1000, "wall_s": 120.0 if visual else 60.0,
                                  "steps_per_s": 10.0,
                                  "health": {"agreement": 0.9, "exploitation_suspected": False}
                                  if visual else {}},
                        "eval": {"success_rate": sr, "mean_episode_length": 100 * (1 - sr),
                                 "test_ms_per_step": 3.0 if visual else 1.0}}))
                    pd.DataFrame({"step": [500, 1000], "success_rate": [sr / 2, sr]}).to_csv(
                        d / "curve.csv", index=False)
    return tmp_path


def test_table_cells_and_wilcoxon_match_scipy(store):
    df = gather_results(store)
    assert len(df) == len(TASKS) * len(ALGOS) * len(REWARDS) * len(SEEDS)
    report = write_report(store).read_text()
    # Table 4 cell: mean ± std over seeds, with the paper's value in brackets
    vals = [100 * known_success("reacher", "td3", "sparse", s) for s in SEEDS]
    cell = f"{np.mean(vals):.1f} ± {np.std(vals):.1f}% [8%]"
    row = next(line for line in report.splitlines() if line.startswith("| reacher | TD3 |"))
    assert cell in row
    # Table 5: visual / oracle training-time ratio 2.00, test-time ratio 3.00
    row5 = [line for line in report.splitlines() if line.startswith("| pendulum | SAC |")][-1]
    assert "| 2.00 |" in row5 and "| 3.00 |" in row5
    # Wilcoxon p-values computed independently with scipy
    tests = {(t["comparison"], t["subset"]): t for t in reward_tests(df)}
    for a, b in (("dense", "sparse"), ("visual-dense", "visual-sparse")):
        for subset, algos in (("with PPO", ALGOS), ("without PPO", ALGOS[:3])):
            x = [known_success(t, al, a, s) for t in TASKS for al in algos for s in SEEDS]
            y = [known_success(t, al, b, s) for t in TASKS for al in algos for s in SEEDS]
            got = tests[(f"{a} vs {b}", subset)]
            assert got["n"] == len(x)
            expect = stats.wilcoxon(x, y).pvalue
            assert got["p"] == pytest.approx(expect, rel=1e-9)
            assert f"{got['p']:.3g}" in report
    assert "IQM" in report and "P(dense > sparse)" in report
    assert (store / "curves.png").stat().st_size > 1000
    assert "\\begin{tabular}" in (store / "tables" / "table4.tex").read_text()



def test_the_sign_flip_test_equals_scipys_wilcoxon_to_the_last_bit():
    """Where scipy's wilcoxon runs its exact permutation test (ties or zero differences,
    n <= 13), the report computes it in one array: the same p and statistic, bit for bit;
    the rest goes to scipy. Success rates in tenths, as a study's are (ties and zeros)."""
    import warnings

    from visreward.report.stats import _ties_or_zeros, wilcoxon

    rng = np.random.default_rng(0)
    cases = [(rng.integers(0, 11, n) / 10, rng.integers(0, 11, n) / 10)
             for n in [*range(1, 10)] * 6 + [12]]
    cases += [(np.array([0.9, 1.0, 0.5]), np.array([0.9, 0.2, 0.5]))]  # zeros
    flips = 0
    for x, y in cases:
        if np.allclose(x, y):
            continue
        flips += _ties_or_zeros(x - y)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            expect = stats.wilcoxon(x, y)
        got = wilcoxon(x, y)
        assert (got["p"], got["statistic"]) == (float(expect.pvalue),
                                                float(expect.statistic)), (x, y)
    assert flips >= 30  # the sign-flip path, not scipy's, gave 33 of the 56


def test_tables_list_rows_in_the_papers_order(store):
    """results.csv is gathered in path order (PPO before SAC and TD3); Tables 4 and 5 list
    tasks and algorithms as the paper does, or in the study config's order when it has one."""
    lines = write_report(store).read_text().splitlines()
    start = lines.index("## Table 4: success rate and mean episode length (mean ± std over seeds)")
    rows = [tuple(c.strip() for c in line.split("|")[1:3]) for line in lines[start + 4:]
            if line.startswith("| pendulum |") or line.startswith("| reacher |")][:8]
    assert rows == [(t, a.upper()) for t in TASKS for a in ALGOS]
    config = {"tasks": ["reacher", "pendulum"], "algorithms": ["sac", "ddpg", "td3", "ppo"]}
    (store / "study.json").write_text(json.dumps({"config": config}))
    lines = write_report(store).read_text().splitlines()
    start = lines.index("## Table 4: success rate and mean episode length (mean ± std over seeds)")
    first = [line.split("|")[1:3] for line in lines[start + 4:start + 6]]
    assert [[c.strip() for c in r] for r in first] == [["reacher", "SAC"], ["reacher", "DDPG"]]


def test_timing_warning_names_runs_of_equal_cost_at_unequal_speeds(store):
    report = write_report(store).read_text()
    assert "Timing warning" not in report  # every synthetic run trains at 10 steps/s
    p = store / "runs" / "reacher" / "sac" / "sparse" / "seed1" / "result.json"
    r = json.loads(p.read_text())
    r["train"]["steps_per_s"] = 4.0  # dense and sparse cost the same: 2.5x apart
    p.write_text(json.dumps(r))
    gather_results(store)
    report = write_report(store).read_text()
    assert "Timing warning" in report
    assert "- reacher SAC oracle: 4.0 to 10.0 steps/s over 4 runs" in report
    assert "pendulum SAC oracle" not in report and "reacher SAC visual" not in report


def test_small_n_warning():
    df = pd.DataFrame({"task": ["pendulum"] * 4, "algo": ["sac"] * 4, "seed": [0, 1, 0, 1],
                       "reward": ["dense", "dense", "sparse", "sparse"],
                       "success_rate": [0.9, 0.8, 0.5, 0.4]})
    t = next(t for t in reward_tests(df) if t["comparison"] == "dense vs sparse")
    assert t["n"] == 2 and "cannot reach p < 0.05" in t["warning"]


def test_cnn_vs_tcnn_downstream_section(store):
    """Visual runs rewarded by a second architecture: Tables 4/5 keep the primary one, the
    downstream section compares both with a Wilcoxon test checked against scipy."""
    def cnn_success(t, a, r, s):
        return round(known_success(t, a, r, s) - 0.2 - 0.01 * ALGOS.index(a) - 0.003 * s, 4)

    for t in TASKS:
        for a in ALGOS:
            for r in REWARDS[2:]:
                for s in SEEDS:
                    src = json.loads((store / "runs" / t / a / r / f"seed{s}" /
                                      "result.json").read_text())
                    src["spec"]["classifier"] = f"x/{t}-cnn.pt"
                    src["spec"]["tag"] = "cnn"
                    src["eval"]["success_rate"] = cnn_success(t, a, r, s)
                    d = store / "runs" / t / a / f"{r}@cnn" / f"seed{s}"
                    d.mkdir(parents=True)
                    (d / "result.json").write_text(json.dumps(src))
    (store / "study.json").write_text(json.dumps({"config": {"reward_classifiers": ["tcnn"]}}))
    df = gather_results(store)
    assert set(df[visual_mask(df.reward)].reward_arch) == {"tcnn", "cnn"}
    report = write_report(store).read_text()
    # Table 4 still shows the T-CNN runs only
    vals = [100 * known_success("reacher", "td3", "visual-dense", s) for s in SEEDS]
    row = next(line for line in report.splitlines() if line.startswith("| reacher | TD3 |"))
    assert f"{np.mean(vals):.1f} ± {np.std(vals):.1f}%" in row
    section = report.split("## CNN vs T-CNN downstream")[1]
    keys = [(t, a, r, s) for t in TASKS for a in ALGOS for r in REWARDS[2:] for s in SEEDS]
    x = [known_success(*k) for k in keys]
    y = [cnn_success(*k) for k in keys]
    p = stats.wilcoxon(x, y).pvalue
    assert f"| tcnn vs cnn | {len(keys)} | " in section and f"{p:.3g}" in section
    v = [100 * cnn_success("pendulum", a, "visual-sparse", s) for a in ALGOS for s in SEEDS]
    assert "| pendulum | visual-sparse | " in section
    assert f"{np.mean(v):.1f} ± {np.std(v):.1f}" in section


def test_curves_are_those_of_the_reports_runs(store):
    """Table 3 reads each reported run's curve by its slug: a visual run stored under its
    classifier-tagged slug is drawn, a curve left by a run outside the results is not."""
    from visreward.report.curves import load_curves

    src = store / "runs" / "pendulum" / "sac" / "visual-dense"
    dst = src.with_name("visual-dense@tcnn")
    src.rename(dst)
    for s in SEEDS:
        res = dst / f"seed{s}" / "result.json"
        res.write_text(json.dumps({**json.loads(res.read_text()),
                                   "slug": f"pendulum/sac/visual-dense@tcnn/seed{s}"}))
    stray = store / "runs" / "pendulum" / "sac" / "visual-dense@cnn" / "seed0"
    stray.mkdir(parents=True)
    pd.DataFrame({"step": [500], "success_rate": [0.123]}).to_csv(stray / "curve.csv")
    curves = load_curves(store, gather_results(store))
    sac = curves[(curves.task == "pendulum") & (curves.algo == "sac")
                 & (curves.reward == "visual-dense")]
    assert len(sac) == 2 * len(SEEDS)
    assert 0.123 not in set(sac.success_rate)
    assert set(curves.reward) == set(REWARDS)


def test_visual_runs_are_those_the_reward_registry_calls_visual(monkeypatch):
    """Whether a run is visual is asked of the reward registry, not read off its name."""
    from visreward.errors import UnknownNameError
    from visreward.report import _health_section
    from visreward.report.tables import table5, visual_mask
    from visreward.rewards import REWARDS, RewardSpec, get_reward

    learned = RewardSpec("learned", True, transform=get_reward("visual-dense").transform)
    monkeypatch.setitem(REWARDS._entries, "learned", learned)
    df = pd.DataFrame({"task": ["pendulum"] * 2, "algo": ["sac"] * 2,
                       "reward": ["dense", "learned"], "seed": [0, 0],
                       "train_wall_s": [60.0, 180.0], "test_ms_per_step": [1.0, 4.0],
                       "steps_per_s": [10.0, 10.0], "reward_arch": ["", "tcnn"],
                       "agreement": [None, 0.8], "exploitation_suspected": [None, False],
                       "slug": ["pendulum/sac/dense/seed0",
                                "pendulum/sac/learned@tcnn/seed0"]})
    assert visual_mask(df.reward).tolist() == [False, True]
    _, rows = table5(df)
    assert rows[0][2:8] == ["1.00", "3.00", "3.00", "1.00", "4.00", "4.00"]
    assert "| pendulum/sac/learned@tcnn/seed0 | 0.8 | no |" in _health_section(df)
    with pytest.raises(UnknownNameError, match="visual-dense"):
        visual_mask(pd.Series(["visual-dens"]))


def test_reward_column_is_the_plain_name_of_a_tagged_run(store):
    src = store / "runs" / "pendulum" / "sac" / "visual-dense"
    src.rename(src.with_name("visual-dense@tcnn"))
    for s in SEEDS:
        res = src.with_name("visual-dense@tcnn") / f"seed{s}" / "result.json"
        r = json.loads(res.read_text())
        r["spec"]["tag"] = "tcnn"
        res.write_text(json.dumps({**r, "slug": f"pendulum/sac/visual-dense@tcnn/seed{s}"}))
    df = gather_results(store)
    tagged = df[df.slug.str.contains("@")]
    assert len(tagged) == len(SEEDS) and set(tagged.reward) == {"visual-dense"}
    assert set(tagged.reward_arch) == {"tcnn"}


def test_demonstrations_section_compares_each_reward_with_and_without(tmp_path):
    """Runs with demo_ratio 0.5 and 0 of the same reward: the section gives each arm's
    success and time to skill, and per reward a paired Wilcoxon test (scipy's) and the
    probability of improvement; the paper's tables keep the ratio-0 runs only."""
    succ = {}
    for t in TASKS:
        for r in ("sparse", "visual-sparse"):
            for ratio in (0.0, 0.5):
                for s in (0, 1, 2):
                    sr = round((0.9 if ratio else 0.1) - 0.05 * s - 0.1 * TASKS.index(t), 3)
                    succ[(t, r, ratio, s)] = sr
                    slug = f"{r}+demos0.5" if ratio else r
                    d = tmp_path / "runs" / t / "sac" / slug / f"seed{s}"
                    d.mkdir(parents=True)
                    skill = {"level": 0.8, "step": 5000 + 1000 * s, "wall_s": 600.0} \
                        if ratio else None
                    visual = get_reward(r).visual
                    (d / "result.json").write_text(json.dumps({
                        "spec": {"task": t, "algo": "sac", "reward": r, "seed": s,
                                 "steps": 1000, "demo_ratio": ratio,
                                 "classifier": f"x/{t}-tcnn.pt" if visual else None},
                        "train": {"steps": 1000, "wall_s": 60.0, "steps_per_s": 10.0,
                                  "time_to_skill": skill,
                                  "health": {"agreement": 0.99, "exploitation_suspected": False}
                                  if visual else {}},
                        "eval": {"success_rate": sr, "mean_episode_length": 50,
                                 "test_ms_per_step": 1.0}}))
    text = write_report(tmp_path).read_text()
    section = text.split("## Demonstrations in the learner")[1]
    with_demos = [succ[(t, "sparse", 0.5, s)] for t in TASKS for s in (0, 1, 2)]
    without = [succ[(t, "sparse", 0.0, s)] for t in TASKS for s in (0, 1, 2)]
    p = stats.wilcoxon(with_demos, without).pvalue
    row = next(line for line in section.splitlines() if line.startswith("| sparse | 0.5 |"))
    cells = [c.strip() for c in row.split("|")[1:-1]]
    assert cells[2] == "6" and float(cells[5]) == pytest.approx(p, abs=5e-4)
    assert float(cells[6]) == 1.0  # every run with demonstrations beats its pair
    arm = next(line for line in section.splitlines()
               if line.startswith("| pendulum | sac | visual-sparse@tcnn | 0.5 |"))
    assert "85.0 ± 4.1" in arm and "3/3: 6000 steps, 10.0 min" in arm and "| 0.99 |" in arm
    table4 = text.split("## Table 4")[1].split("##")[0]
    assert "85.0" not in table4  # the paper's tables hold the ratio-0 runs only


def test_a_results_csv_without_slugs_gets_the_run_specs_slugs(store):
    """Found in issue 26's review: the report rebuilt a missing slug by hand and dropped
    RunSpec.slug's ``+refine`` suffix, so a refining run's row took its fixed twin's name."""
    from visreward.agents import RunSpec

    df = gather_results(store)
    vd = df[(df.reward == "visual-dense") & (df.task == "pendulum") & (df.algo == "sac")]
    df = pd.concat([df, vd.assign(refine="vice", success_rate=0.05)])
    df.drop(columns=["slug"]).to_csv(store / "results.csv", index=False)
    text = write_report(store).read_text()
    want = RunSpec(task="pendulum", algo="sac", reward="visual-dense", seed=0, steps=10,
                   classifier="c.pt", tag="tcnn", refine="vice").slug
    assert want == "pendulum/sac/visual-dense@tcnn+vice/seed0"
    assert f"| {want} |" in text


def _control_run(root, t, arm, s, sr, control="", reward=None):
    slug = {"bc-only": "bc-only+demos0.5", "no-demo-batch": f"{reward}+demos0.5+no-demo-batch"
            }.get(control, f"{arm}+demos0.5")
    d = root / "runs" / t / "sac" / slug / f"seed{s}"
    d.mkdir(parents=True)
    reward = reward or arm
    visual = get_reward(reward).visual
    (d / "result.json").write_text(json.dumps({
        "spec": {"task": t, "algo": "sac", "reward": reward, "seed": s, "steps": 1000,
                 "demo_ratio": 0.5, "control": control,
                 "classifier": f"x/{t}-tcnn.pt" if visual else None},
        "train": {"steps": 1000, "wall_s": 60.0, "steps_per_s": 10.0,
                  "health": {"agreement": 0.99, "exploitation_suspected": False}
                  if visual else {}},
        "eval": {"success_rate": sr, "mean_episode_length": 50, "test_ms_per_step": 1.0}}))


def test_the_controls_table_says_whether_the_reward_beats_constant_and_bc_only(tmp_path):
    """A study of demonstration runs only, with the controls: per task each reward against
    constant and bc-only (rliable's POI over seeds, scipy's Wilcoxon), and the one-change
    ablation against its no-demo-batch arm."""
    seeds = range(6)
    for s in seeds:
        _control_run(tmp_path, "reacher", "visual-sparse", s, 0.8 + 0.01 * s)
        _control_run(tmp_path, "reacher", "constant", s, 0.02 * s)
        _control_run(tmp_path, "reacher", "bc-only", s, 0.85 + 0.01 * s, control="bc-only",
                     reward="constant")
        _control_run(tmp_path, "reacher", "x", s, 0.1 + 0.01 * s, control="no-demo-batch",
                     reward="visual-sparse")
    text = write_report(tmp_path).read_text()
    section = text.split("## Does the reward matter?")[1]
    rows = {line.split("|")[5].strip(): [c.strip() for c in line.split("|")[1:-1]]
            for line in section.splitlines() if line.startswith("| reacher | sac |")}
    vs_constant = next(r for r in section.splitlines()
                       if "| visual-sparse@tcnn | constant |" in r).split("|")[1:-1]
    cells = [c.strip() for c in vs_constant]
    p = stats.wilcoxon([0.8 + 0.01 * s for s in seeds], [0.02 * s for s in seeds]).pvalue
    assert cells[5] == "6" and cells[6] == "82.5" and cells[7] == "5.0"
    assert float(cells[8]) == pytest.approx(p, abs=5e-4)
    assert float(cells[9]) == 1.0 and cells[11] == "yes"
    vs_bc = next(r for r in section.splitlines() if "| visual-sparse@tcnn | bc-only |" in r)
    poi = float(vs_bc.split("|")[10])
    assert poi < 0.1 and "| no |" in vs_bc  # the clone did better: no claim
    ablation = next(r for r in section.splitlines()
                    if "| visual-sparse@tcnn+no-demo-batch |" in r)
    assert "| 82.5 | 12.5 |" in ablation
    assert rows  # and the arms' own table lists every arm
    arms = text.split("## Demonstrations in the learner")[1].split("## Does")[0]
    for arm in ("bc-only", "constant", "visual-sparse@tcnn", "visual-sparse@tcnn+no-demo-batch"):
        assert f"| reacher | sac | {arm} | 0.5 |" in arms, arm
