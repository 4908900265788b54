"""Every tutorial's fast mode runs; the package's functions pass the exercises they match
(the exercises themselves: tests/test_exercises.py)."""

import csv
import dataclasses
import importlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mini_drlcma import ddpg, dqn, mlp, param_noise
from mini_drlcma.param_noise import AdaptiveSigma

ROOT = Path(__file__).resolve().parent.parent
TUTORIALS = sorted((ROOT / "tutorials").glob("0[0-6]_*.py"))
EXERCISES = ROOT / "tutorials" / "exercises"


@pytest.mark.parametrize("script", TUTORIALS, ids=lambda p: p.name)
@pytest.mark.slow
def test_tutorial_fast_mode_runs(script, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(script), "--fast"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]   # the tutorials assert what they teach
    assert done.stdout.strip()
    assert not list(tmp_path.glob("*.png"))            # pictures go under runs/tutorials/
    if script.name[:2] in ("01", "02", "03"):           # they end saying what they showed
        assert done.stdout.splitlines()[-1].startswith("shown: ")
    if script.name[:2] == "04":                         # 100 warm-up steps: episode 1 is random
        assert "      1 " in done.stdout and done.stdout.count("warm-up (random actions)") == 1


def png_size(path) -> tuple:
    """(width, height) of a PNG file, from its IHDR header."""
    header = Path(path).read_bytes()[16:24]
    return int.from_bytes(header[:4], "big"), int.from_bytes(header[4:], "big")


@pytest.mark.slow
def test_tutorials_write_their_pictures_under_runs_tutorials(tmp_path):
    pytest.importorskip("matplotlib")  # the pictures need the plot extra
    environment, cmaes = (next(ROOT.glob(f"tutorials/{n}_*.py")) for n in ("01", "03"))
    for script in environment, cmaes:
        done = subprocess.run([sys.executable, str(script), "--fast"], cwd=tmp_path,
                              env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True,
                              text=True, timeout=60)
        assert "runs/tutorials/" in done.stdout
        if script == environment:                       # 01 says what it saved, not the frame
            width, height = png_size(tmp_path / "runs" / "tutorials" / "magman.png")
            assert f"saved runs/tutorials/magman.png: the rendered frame with a key, {width} × " \
                   f"{height} pixels" in done.stdout and "(80, 320, 3)" not in done.stdout
    assert {p.name for p in (tmp_path / "runs" / "tutorials").iterdir()} == {"magman.png",
                                                                            "cmaes.png"}


def tutorial_module(filename: str):
    """A tutorial imported as a module (its ``__main__`` block not run)."""
    spec = importlib.util.spec_from_file_location(filename[3:-3], ROOT / "tutorials" / filename)
    tutorial = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tutorial)
    return tutorial


@pytest.mark.parametrize("change", [
    dict(),                                               # Magman, λ = 22, K = 1
    # Pendulum starts at random: the env seeds of every phase matter; clipping acts
    dict(env_id="Pendulum-v1", env_kwargs=(("max_episode_steps", 20),), rollouts=2,
         popsize=6, clip_norm=0.05),
    # binary rewards: every return is 0, so the tie rules of θ* and of the best policy decide
    dict(env_kwargs=(("max_seconds", 0.4), ("reward_type", "binary")), popsize=6),
], ids=["magman", "pendulum", "ties"])
def test_the_method_in_one_file_gives_run_methods_numbers(change, monkeypatch):
    """Tutorial 00 writes run_method out: every number of a small trial is the same."""
    from mini_drlcma.cmaes import CMAES
    from mini_drlcma.finetune import Trial, run_method
    from mini_drlcma.study.runtime import cmaes_digest
    tutorial = tutorial_module("00_the_method_in_one_file.py")
    change = dict(change)
    ddpg = dataclasses.replace(tutorial.FAST.ddpg, clip_norm=change.pop("clip_norm", 10.0))
    cfg = dataclasses.replace(tutorial.FAST, episodes=80, test_episodes=3, ddpg=ddpg, **change)
    mine = tutorial.the_method(cfg, seed=3, log=None)
    told, tell = [], CMAES.tell

    def recording_tell(es, X, f):                 # run_method's fitnesses, as told
        told.append(np.array(f))
        return tell(es, X, f)
    monkeypatch.setattr(CMAES, "tell", recording_tell)
    trial = Trial(cfg, seed=3)
    res = run_method(trial)
    drl = cfg.switch_episode
    assert res.returns[:drl] == mine.drl_returns and res.phases[:drl] == ["drl"] * drl
    assert np.isfinite(mine.theta_star_return) and res.switch_return == mine.theta_star_return
    assert res.sigma0 == mine.sigma0
    assert len(told) == len(mine.fitnesses) >= 3              # every generation's fitnesses
    for theirs, ours in zip(told, mine.fitnesses):
        np.testing.assert_array_equal(theirs, ours)
    np.testing.assert_array_equal(res.returns[drl:], np.concatenate(
        [r.ravel() for r in mine.cmaes_returns]))
    assert cmaes_digest(trial.es) == cmaes_digest(mine.es)   # CMA-ES's final state, bit for bit
    assert res.best_return == mine.best_return
    np.testing.assert_array_equal(res.best_policy.head_vector(), mine.best_policy.head_vector())
    assert (res.test_mean, res.test_std) == (mine.test.mean, mine.test.std)


def test_the_method_in_one_file_refuses_what_it_does_not_write_out():
    tutorial = tutorial_module("00_the_method_in_one_file.py")
    for change, message in ((dict(switch_episode=0), "switch_episode must lie in 1..episodes-1"),
                            (dict(head_layers=1), "head_layers must be None here"),
                            (dict(algo="dqn"), "algo 'ddpg' only")):
        with pytest.raises(ValueError, match=message):
            tutorial.check(dataclasses.replace(tutorial.FAST, **change))


def run_paper_experiment(tmp_path, *args):
    """Tutorial 07 in fast mode with ``args``; returns its stdout (after checking it exited 0)."""
    script = ROOT / "tutorials" / "07_paper_magman_experiment.py"
    done = subprocess.run([sys.executable, str(script), "--fast", "--workers", "1", *args,
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Exception ignored" not in done.stderr   # the workers free their Magman envs at exit
    return done.stdout


@pytest.mark.slow
def test_paper_experiment_with_two_seeds_prints_their_values_and_no_interval(tmp_path):
    out = run_paper_experiment(tmp_path, "--trials", "2", "--arms", "fine-tuned", "ddpg-alone",
                               "--exploration", "0.5")
    lines = [line for line in out.splitlines()
             if line.startswith(("DDPG(5) -> CMA-ES(0.5) ", "DDPG alone ")) or "paired by" in line]
    assert len(lines) == 3 and all("(seeds " in line and "[" not in line for line in lines)
    assert "(seeds a, b): the 2 seeds' own values, too few seeds for an interval" in out
    assert 'docs/lab.md, "Reading the tables"' in out


@pytest.mark.slow
def test_paper_experiment_runs_one_arm_per_switch_and_exploration(tmp_path):
    out = run_paper_experiment(tmp_path, "--trials", "1", "--switch", "3", "6", "--exploration",
                               "0.5", "--head-layers", "1")
    arms = [line.split(":")[0] for line in out.splitlines() if ": 1 trial in " in line]
    assert arms == ["DDPG(3) -> CMA-ES(0.5, last 1 layer(s))", "DDPG(6) -> CMA-ES(0.5, last 1 layer(s))",
                    "DDPG alone", "CMA-ES alone (initial, last 1 layer(s))",
                    "CMA-ES alone (zero, last 1 layer(s))"]
    assert "gap to best" in out and "θ* at the switch" in out


# --- the package's own functions against the exercises' written-out references ----
# (tests/test_exercises.py holds the exercises' own tests and the lecturer's solutions;
# here the exercises serve as independent references for the package functions that
# have the same contract as an exercise's blank, so a wrong package function fails.)

PACKAGE_ANSWERS = {
    "ex02_layer_norm_backward": lambda: (mlp.layer_norm_backward,),
    "ex03_td_target": lambda: (dqn.td_target,),
    "ex05_actor_gradient": lambda: (ddpg.actor_gradient,),
    "ex08_adaptive_sigma": lambda: (lambda sigma, d, delta, alpha=1.01:
                                    AdaptiveSigma(sigma, delta, alpha).update(d),),
    "ex09_flatten_head": lambda: (mlp.flatten, lambda vec, like: mlp.unflatten(vec, like=like)),
    "ex10_action_distances": lambda: (param_noise.ddpg_distance, param_noise.dqn_distance),
}


def load(name):
    sys.path.insert(0, str(EXERCISES))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(EXERCISES))


@pytest.mark.parametrize("name", sorted(PACKAGE_ANSWERS))
def test_the_packages_functions_pass_the_exercises_they_match(name, capsys):
    shipped = load(f"checks.{name}")
    assert load("checking").run_check(shipped.NAME,
                                      lambda: shipped.compare(*PACKAGE_ANSWERS[name]())) is True
    assert capsys.readouterr().out.startswith("PASS")


def test_without_minatar_the_tutorials_say_how_to_install_it(tmp_path):
    script = ROOT / "tutorials" / "08_pixel_experiment.py"
    hide = ("import runpy, sys; sys.modules['minatar'] = None; "
            f"sys.argv = [{str(script)!r}, '--fast']; runpy.run_path(sys.argv[0], run_name='__main__')")
    done = subprocess.run([sys.executable, "-c", hide], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith("error: --env MinAtar/Breakout-v1 needs MinAtar") and \
        "pip install 'mini_drlcma[minatar]'" in done.stderr and done.stderr.count("\n") == 1
    help_07 = subprocess.run([sys.executable, str(ROOT / "tutorials" /
                                                  "07_paper_magman_experiment.py"), "--help"],
                             capture_output=True, text=True, timeout=60).stdout
    assert "{paper,released-code}" in help_07 and "minatar" not in help_07


@pytest.mark.slow
def test_pixel_experiment_fast_mode_prints_table_2(tmp_path):
    pytest.importorskip("minatar")
    script = ROOT / "tutorials" / "08_pixel_experiment.py"
    done = subprocess.run([sys.executable, str(script), "--fast"], cwd=tmp_path,
                          env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    for row in ("DQN, θ* (best training episode)", "distilled head, before CMA-ES",
                "DQN -> distilled head -> CMA-ES", "CMA-ES minus DQN θ*"):
        assert row in done.stdout
    # --replot prints the same table from the run's files
    again = subprocess.run([sys.executable, str(script), "--fast", "--replot",
                            "runs/tutorials/pixels_fast"], cwd=tmp_path,
                           env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True,
                           text=True, timeout=60)
    table = lambda out: [line for line in out.splitlines() if " ± " in line]  # noqa: E731
    assert again.returncode == 0 and table(again.stdout) == table(done.stdout) != []


@pytest.mark.slow
def test_switch_study_fast_mode_and_replot(tmp_path):
    script = ROOT / "tutorials" / "09_when_to_switch.py"
    run = lambda *extra: subprocess.run([sys.executable, str(script), "--fast", *extra],  # noqa: E731
                                        cwd=tmp_path, env=dict(os.environ, MPLBACKEND="Agg"),
                                        capture_output=True, text=True, timeout=120)
    done = run()
    assert done.returncode == 0, done.stderr[-2000:]
    assert "cells above DDPG alone at the same budget" in done.stdout
    rows = (tmp_path / "runs/tutorials/switch_fast/cells.csv").read_text().splitlines()
    assert rows[0].startswith("cell,switch,exploration,head") and len(rows) == 1 + 11 * 2
    again = run("--replot")
    table = lambda out: [ln for ln in out.splitlines()  # noqa: E731
                         if ln.startswith(("switch ", "DDPG alone ", "CMA-ES alone "))]
    assert again.returncode == 0 and table(again.stdout) == table(done.stdout) != []
    assert all("(seeds " in ln and "[" not in ln for ln in table(done.stdout))   # 2 seeds


def test_switch_study_released_code_grid_is_fig3_as_the_authors_code_runs_it():
    spec = importlib.util.spec_from_file_location("when_to_switch",
                                                  ROOT / "tutorials" / "09_when_to_switch.py")
    tutorial = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tutorial)
    from mini_drlcma.study.branching import drl_setting
    from mini_drlcma.variants.released_code import ReleasedCodeConfig
    from mini_drlcma.study.runtime import make_trial
    cells = tutorial.grid(fast=False, preset="released-code")
    assert list(cells) == [f"switch {s}, eps0 {e}, all" for s in (50, 200, 1000)
                           for e in (0.25, 0.5)] + ["DDPG alone"]
    assert all(type(cfg) is ReleasedCodeConfig and cfg.head_layers is None
               for cfg in cells.values())
    assert len({drl_setting(cfg) for cfg in cells.values()}) == 1      # one DRL run per seed
    lengths = [make_trial(cells[f"switch {s}, eps0 0.5, all"], 0).drl_length()
               for s in (50, 200, 1000)]
    assert lengths == [49, 199, 999]                # the switch at the start of the episode


def test_table2_grid_is_the_issue_of_one_dqn_run_branched_by_frames():
    spec = importlib.util.spec_from_file_location(
        "table2", ROOT / "tutorials" / "10_table2_as_the_paper_ran_it.py")
    tutorial = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tutorial)
    from mini_drlcma.study.branching import drl_setting
    cells = tutorial.grid(fast=False)
    assert len({drl_setting(cfg) for cfg in cells.values()}) == 1      # one DQN run per seed
    grid = {(cfg.dqn.max_steps, cfg.exploration, cfg.cmaes_frames, cfg.head_from_zero)
            for cfg in cells.values()}
    assert grid == ({(s, e, 500_000, False) for s in (250_000, 500_000, 1_000_000)
                     for e in (0.1, 0.25, 0.5)}
                    | {(500_000, e, 2_000_000, False) for e in (0.1, 0.25, 0.5)}
                    | {(250_000, 0.5, 500_000, True), (1_000_000, 0.5, 500_000, True)})
    assert all(cfg.rescore_top == 5 and cfg.rescore_episodes == 20 and cfg.test_stages
               and cfg.cmaes_episodes is None and cfg.test_episodes == 100
               for cfg in cells.values())


def test_table2_merges_the_rows_of_seeds_run_in_separate_folders(tmp_path):
    spec = importlib.util.spec_from_file_location(
        "table2", ROOT / "tutorials" / "10_table2_as_the_paper_ran_it.py")
    tutorial = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tutorial)

    def write(name, seeds):
        path = tmp_path / name
        rows = [dict({key: 0 for key in tutorial.COLUMNS}, cell="switch 1, eps0 0.5",
                     start="theta*", trial=t, seed=seed) for t, seed in enumerate(seeds)]
        tutorial.write_rows(str(path), rows, tutorial.COLUMNS)
        return str(path)

    first, second = write("a.csv", [0, 1]), write("b.csv", [2, 3])
    assert [r["seed"] for r in tutorial.merged_rows([first, second])] == [0, 1, 2, 3]
    with pytest.raises(ValueError, match=r"--table: seed 1 is in both"):
        tutorial.merged_rows([first, write("c.csv", [1, 4])])
    with pytest.raises(ValueError, match=r"--table: .*nope.csv: no such file"):
        tutorial.merged_rows([first, str(tmp_path / "nope.csv")])


def load_tutorial(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tutorials" / f"{name}.py")
    tutorial = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tutorial)
    return tutorial


def test_table2_lab_ends_with_its_own_difference_against_the_paper_scale_answer(capsys):
    tutorial = load_tutorial("10_table2_as_the_paper_ran_it")
    half, full = tutorial.LAB_FRAMES // 2, tutorial.LAB_FRAMES

    def rows(picks):       # seeds 0 and 1; DQN alone's final networks test 2.0 and 3.0
        return ([dict(switch_frames=half, seed=s, drl_last_50k=0.5, paper_pick_test=p)
                 for s, p in enumerate(picks)]
                + [dict(switch_frames=full, seed=s, drl_last_50k=0.9, drl_final_test=2.0 + s)
                   for s in range(2)])
    for picks, verdict in (((3.5, 3.5), "+1.00 (seeds +1.50, +0.50): CMA-ES ahead, the reverse of"),
                           ((1.0, 2.0), "-1.00 (seeds -1.00, -1.00): DQN ahead, as in")):
        tutorial.check_lab_finding(rows(picks))
        last = capsys.readouterr().out.splitlines()[-1]
        assert f"minus DQN alone at {full} frames" in last and verdict in last, last
        assert "the paper-scale answer, where DQN alone at 1M frames beats" in last


def test_every_lab_run_ends_with_what_it_shows_and_what_it_cannot(capsys):
    from types import SimpleNamespace
    trial = lambda best, n=1: SimpleNamespace(returns=[best] * n)  # noqa: E731
    paper = load_tutorial("07_paper_magman_experiment")
    paper.check_lab_finding([("DDPG alone", [trial(-0.5), trial(-0.4)]),
                             ("DDPG(50) -> CMA-ES(0.5)", [trial(-1.0), trial(-1.1)])])
    switch = load_tutorial("09_when_to_switch")
    switch.check_lab_finding([("switch 50, eps0 0.5, all", -1.0, -0.6, None, None, 2),
                              ("switch 200, eps0 0.5, all", -0.5, -0.1, None, None, 2),
                              ("DDPG alone", -0.4, 0.0, None, None, 2)])
    srl = load_tutorial("11_state_representation_learning")
    srl.check_lab_run([dict(arm=a, switch_frames=f, seed=s, theta_test=1.0, pick_test=1.0,
                            rescored_test=1.0, cmaes_frames=10) for a in ("off", "on")
                       for f in (1, 2) for s in (0, 1)], trials=2, budget=10, lab=True)
    tighter = load_tutorial("12_tighter_combinations")
    tighter.check_lab([(name, [trial(0.0, tighter.expected_episodes(cfg))] * 2, 0.0, cfg)
                       for name, cfg in tighter.methods(tighter.LAB_EPISODES, False)])
    summaries = [line for line in capsys.readouterr().out.splitlines()
                 if line.startswith("This run")]
    assert len(summaries) == 4
    assert all("; it cannot show" in line and line.endswith(".") for line in summaries)
    assert "with 2 seeds there is no interval" in summaries[0]
    assert "(-0.5000 against -1.0000; DDPG alone -0.4000, at 400 episodes)" in summaries[1]


def test_magman_limit_is_tutorial_13s_documented_realised_return():
    from mini_drlcma.study.experiment import MAGMAN_LIMIT
    limit = json.loads((ROOT / "docs" / "limit" / "limit.json").read_text())["limit"]
    assert MAGMAN_LIMIT == round(limit, 5) == -0.3228


def test_tighter_near_the_limit_counts_seeds_within_one_percent_of_it(capsys):
    from types import SimpleNamespace
    tighter = load_tutorial("12_tighter_combinations")
    assert tighter.NEAR_LIMIT == pytest.approx(-0.32280 * 1.01)
    bests = [-0.3250, -0.3300, -0.3261]        # 1 of 3 within 1 % (-0.32603)
    tighter.near_the_limit([("arm", [SimpleNamespace(returns=[-2.0, b]) for b in bests], 0, None)])
    gaps = np.array(bests) + 0.326028                                 # by hand: 0.99 below
    half = 4.302653 * gaps.std(ddof=1) / np.sqrt(3)                   # t(0.975; 2)
    row = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  arm")][0]
    assert f"{gaps.mean():+.4f} [{gaps.mean() - half:+.4f}, {gaps.mean() + half:+.4f}]" in row, row
    assert row.endswith("(1 of 3 seeds within)")


def table_lines(stdout: str) -> list:
    """The lines of tutorial 07's table and per-seed report, without the wall-time column."""
    lines = []
    for line in stdout.splitlines():
        if line.startswith(("DDPG", "CMA-ES")) and " trials in " not in line:
            lines.append(line.rsplit(None, 1)[0] if "±" in line else line)
    return lines


@pytest.mark.slow
def test_pooling_three_one_seed_folders_gives_the_table_of_one_three_trial_run(tmp_path):
    arms = ["--arms", "fine-tuned", "ddpg-alone", "--exploration", "0.5"]
    for seed in range(3):
        run_paper_experiment(tmp_path / f"student{seed}", "--trials", "1", "--seed", str(seed),
                             *arms)
    together = run_paper_experiment(tmp_path / "together", "--trials", "3", "--seed", "0", *arms)
    script = ROOT / "tutorials" / "07_paper_magman_experiment.py"
    pooled = subprocess.run([sys.executable, str(script), "--fast", *arms, "--pool",
                             *(str(tmp_path / f"student{s}") for s in range(3)),
                             "--out", str(tmp_path / "pooled")], capture_output=True, text=True,
                            timeout=120, env=dict(os.environ, MPLBACKEND="Agg"))
    assert pooled.returncode == 0, pooled.stderr[-2000:]
    assert "paired by seed, 3 seeds" in pooled.stdout
    assert table_lines(pooled.stdout) == table_lines(together)
    assert len(table_lines(together)) >= 6


@pytest.mark.slow
def test_pooling_refuses_a_seed_twice_another_configuration_and_another_kind(tmp_path):
    script = ROOT / "tutorials" / "07_paper_magman_experiment.py"
    arms = ["--arms", "ddpg-alone"]
    for name in ("a", "b"):
        run_paper_experiment(tmp_path / name, "--trials", "1", *arms)
    run_paper_experiment(tmp_path / "longer", "--trials", "1", "--seed", "1", "--episodes", "30",
                         *arms)

    def pool(*folders, mode="--fast"):
        done = subprocess.run([sys.executable, str(script), mode, *arms, "--pool",
                               *(str(tmp_path / f) for f in folders), "--out",
                               str(tmp_path / "p")], capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
        return done.stderr
    assert "seed 0 of DDPG alone is in both" in pool("a", "b")
    assert "ran another configuration" in pool("a", "longer")
    assert "holds a run of tutorial 07 (fast), not of tutorial 07 (lab)" in pool("a", mode="--lab")
    assert "no such folder" in pool("a", "missing")


@pytest.mark.slow
def test_tighter_combinations_fast_mode(tmp_path):
    script = ROOT / "tutorials" / "12_tighter_combinations.py"
    done = subprocess.run([sys.executable, str(script), "--fast", "--workers", "1"], cwd=tmp_path,
                          env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True, text=True,
                          timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    for arm in ("DDPG alone", "DDPG(5) -> CMA-ES(0.5)", "shaped: DDPG alone, CMA-ES noise",
                "guided: DDPG(5) -> DPG-guided CMA-ES(0.5)", "CEM-RL (N = 10, compute-matched)",
                "CEM-RL (N = 10, published)"):
        assert f"{arm}: 2 trials in " in done.stdout
    assert done.stdout.count(" (paired, 2 seeds): max return ") == 4 * 2 + 1
    assert "CEM-RL (N = 10, published) minus CEM-RL (N = 10, compute-matched) (paired" in done.stdout
    saved = json.loads((tmp_path / "runs/tutorials/tighter_fast/experiment.json").read_text())
    assert len(saved) == 6 and all(len(arm["areas"]) == 2 for arm in saved.values())


@pytest.mark.slow
def test_a_class_s_switch_study_tables_pool_by_seed(tmp_path):
    """Students' folders number their trials from 0 each: 09 --table pairs by seed."""
    rows = list(csv.DictReader(open(ROOT / "docs" / "switch" / "cells.csv")))
    paths = []
    for part, seeds in enumerate(([0, 1, 2, 3, 4], [5, 6, 7, 8, 9])):
        path = tmp_path / f"student{part}.csv"
        with open(path, "w", newline="") as f:
            writer = csv.DictWriter(f, rows[0].keys())
            writer.writeheader()
            writer.writerows(dict(r, trial=str(seeds.index(int(r["seed"])))) for r in rows
                             if int(r["seed"]) in seeds)
        paths.append(str(path))
    script = ROOT / "tutorials" / "09_when_to_switch.py"
    done = subprocess.run([sys.executable, str(script), "--table", *paths, "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    assert done.returncode == 0, done.stderr[-2000:]
    assert "switch 1000, eps0 0.1, all (+0.0149 [+0.0015, +0.0387])" in done.stdout

def test_srl_tutorial_arms_are_one_dqn_run_each_branched_by_frames():
    from mini_drlcma.study.branching import drl_setting
    tutorial = load_tutorial("11_state_representation_learning")
    for frames, lab, switches, budget, decay in (
            (1_000_000, False, (250_000, 500_000, 1_000_000), 500_000, 100_000),
            (100_000, False, (25_000, 50_000, 100_000), 50_000, 10_000),
            (1_000_000, True, (10_000, 20_000), 10_000, 10_000)):
        arms = tutorial.arms({"reward": 1.0, "slowness": -0.5}, frames, lab)
        assert set(arms) == {"off", "on"}
        for arm, cells in arms.items():
            assert len({drl_setting(cfg) for cfg in cells.values()}) == 1   # one DQN run
            assert tuple(cfg.dqn.max_steps for cfg in cells.values()) == switches
            for cfg in cells.values():
                assert (cfg.cmaes_frames, cfg.dqn.epsilon_decay_steps) == (budget, decay)
                assert (cfg.exploration, cfg.rescore_top, cfg.rescore_episodes) == (0.1, 5, 20)
        on, off = next(iter(arms["on"].values())), next(iter(arms["off"].values()))
        assert (on.variant, off.variant) == ("srl", "pixels")
        assert on.dqn.srl_weights == dict(value=1.0, reward=1.0, forward=0.0, inverse=0.0,
                                          slowness=-0.5, diversity=0.0, autoencoder=0.0)
        # the arms differ in the SRL weights only
        assert {f: getattr(on.dqn, f) for f in vars(off.dqn)} == vars(off.dqn)
        assert dataclasses.replace(on, dqn=off.dqn).__dict__ == off.__dict__


def srl_rows():
    """Rows of 3 seeds whose values differ widely by seed while every comparison the
    tutorial pairs is the same for each seed: a degenerate interval when paired by seed,
    a wide one when paired by position (the rows come in different seed orders)."""
    level = {0: 0.0, 1: 4.0, 2: 8.0}
    offsets = {("off", 10): (1, 2, 3), ("off", 20): (5, 4, 8),     # θ*, paper pick, re-scored
               ("on", 10): (0, 1, 1), ("on", 20): (2, 6, 4)}
    order = {"off": (2, 0, 1), "on": (0, 1, 2)}
    rows = []
    for (arm, switch), (theta, pick, rescored) in offsets.items():
        for seed in order[arm]:
            b = level[seed]
            rows.append(dict(arm=arm, switch_frames=switch, seed=seed, theta_test=b + theta,
                             pick_test=b + pick, rescored_test=b + rescored, gain=pick - theta,
                             rescored_gain=rescored - theta))
    return rows


def test_srl_table_pairs_every_comparison_by_seed(capsys):
    tutorial = load_tutorial("11_state_representation_learning")
    gains = tutorial.table(srl_rows(), budget=10)
    out = capsys.readouterr().out
    d = lambda x: f"{x:+.2f} [{x:+.2f}, {x:+.2f}]"  # noqa: E731
    # on − off at each switch: θ*; paper pick; re-scored pick
    assert f"switch       10: {d(-1)}; {d(-1)}; {d(-2)}" in out
    assert f"switch       20: {d(-3)}; {d(2)}; {d(-4)}" in out
    # the later switch − the first, after CMA-ES, each arm; then on − off of that change
    assert f"SRL off       20 − 10: {d(2)}; {d(5)}" in out
    assert f"SRL on        20 − 10: {d(5)}; {d(3)}" in out
    assert f"(SRL on − off) of (20 − 10): {d(3)}; {d(-2)}" in out
    # DQN(10) → CMA-ES(+10) against DQN alone's θ* at 20
    assert f"SRL off       10 → 20: {d(-3)}; {d(-2)}" in out
    assert f"SRL on        10 → 20: {d(-1)}; {d(-1)}" in out
    assert gains["paper pick"][("off", 20)] == [-1, -1, -1]
    assert gains["re-scored pick"][("on", 10)] == [1, 1, 1]


def test_srl_pairing_refuses_different_seeds():
    tutorial = load_tutorial("11_state_representation_learning")
    rows = srl_rows()
    a = [r for r in rows if (r["arm"], r["switch_frames"]) == ("on", 10)]
    b = [r for r in rows if (r["arm"], r["switch_frames"]) == ("off", 10) and r["seed"] != 1]
    with pytest.raises(ValueError, match="the seeds differ"):
        tutorial.paired(a, b, "theta_test")


def test_srl_replot_of_the_shipped_lab_run_prints_the_documented_table(tmp_path, capsys,
                                                                        monkeypatch):
    shutil.copy(ROOT / "docs" / "srl" / "cells_lab.csv", tmp_path / "cells.csv")
    monkeypatch.setattr(sys, "argv", ["11", "--replot", "--lab", "--out", str(tmp_path)])
    load_tutorial("11_state_representation_learning").main()
    out = capsys.readouterr().out
    documented = (ROOT / "docs" / "results.md").read_text()
    # two seeds: each mean with the two seeds' own values, no interval
    for line in ("switch    20000: +0.27 (seeds +0.57, -0.03); -0.39 (seeds -0.74, -0.03); "
                 "-0.61 (seeds -1.19, -0.03)",
                 "(SRL on − off) of (20000 − 10000): -0.46 (seeds -1.31, +0.38); "
                 "-0.40 (seeds -0.79, +0.00)",
                 "SRL on     10000 → 20000: -0.27 (seeds +0.00, -0.54); +0.00 (seeds +0.00, +0.00)",
                 "(seeds a, b): the 2 seeds' own values, too few seeds for an interval"):
        assert line in out and line in documented
    assert "[" not in out.split("re-scored − θ*", 1)[1].split("figure:")[0]
    monkeypatch.setattr(sys, "argv", ["11", "--replot", "--out", str(tmp_path)])   # not the lab's
    with pytest.raises(SystemExit) as stop:
        load_tutorial("11_state_representation_learning").main()
    assert stop.value.code == 2
    assert "has the switch points [10000, 20000], these flags [250000, 500000, 1000000]" in \
        capsys.readouterr().err


def test_srl_weight_selection_table_and_pick_follow_from_the_shipped_rows():
    """docs/results.md's seed-100 table is the three shipped runs' rows, and its rule (the
    highest re-scored pick at the last switch) picks B."""
    documented = (ROOT / "docs" / "results.md").read_text()
    read = load_tutorial("11_state_representation_learning").read_cells
    last = {}
    for setting in "ABC":
        for r in read(ROOT / "docs" / "srl" / f"cells_select_{setting}.csv"):
            assert r["seed"] == 100
            name = "SRL off" if r["arm"] == "off" else setting
            line = (f"{name:<10} {r['switch_frames']:>7} {r['theta_test']:>9.2f} "
                    f"{r['pick_test']:>17.2f} {r['rescored_test']:>21.2f}")
            assert line in documented, line
            if r["arm"] == "on" and r["switch_frames"] == 100_000:
                last[setting] = r["rescored_test"]
    assert max(last, key=last.get) == "B"
    assert "The pick is B (2.30; A and C 0.48)" in documented


def test_srl_paper_scale_per_seed_rows_are_the_shipped_rows():
    """docs/results.md's per-seed table of the paper-scale run is the shipped cells file, row
    by row, both arms on the same seeds."""
    documented = (ROOT / "docs" / "results.md").read_text()
    rows = load_tutorial("11_state_representation_learning").read_cells(ROOT / "docs" / "srl" / "cells_1M.csv")
    for r in rows:
        arm = "SRL " + r["arm"]
        line = (f"{arm:<8} {r['switch_frames']:>7} {r['seed']:>4} {r['theta_test']:>9.2f} "
                f"{r['pick_test']:>17.2f} {r['rescored_test']:>21.2f}")
        assert line in documented, line
    for switch in (250_000, 500_000, 1_000_000):
        seeds = {arm: sorted(r["seed"] for r in rows if (r["arm"], r["switch_frames"]) ==
                             (arm, switch)) for arm in ("off", "on")}
        assert seeds["off"] == seeds["on"] and len(seeds["on"]) >= 2, (switch, seeds)


@pytest.mark.slow
def test_srl_tutorial_fast_mode_runs(tmp_path):
    pytest.importorskip("minatar")
    script = ROOT / "tutorials" / "11_state_representation_learning.py"
    done = subprocess.run([sys.executable, str(script), "--fast"], cwd=tmp_path,
                          env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True,
                          text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]   # --fast checks the run's structure
    assert "SRL on − SRL off, paired by seed" in done.stdout
    rows = (tmp_path / "runs" / "tutorials" / "srl_fast" / "cells.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2 * 2                   # arms × switches × seeds


@pytest.mark.slow
@pytest.mark.parametrize("number", ["07", "08", "09", "10", "11", "12"])
def test_every_tutorial_that_runs_trials_takes_resume_dir_and_quiet(number):
    script = next((ROOT / "tutorials").glob(f"{number}_*.py"))
    done = subprocess.run([sys.executable, str(script), "--help"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0 and "--resume [DIR]" in done.stdout and "--quiet" in done.stdout


def table_without_wall_times(stdout: str) -> list:
    """The table lines of a tutorial's output, without the last (wall time) column."""
    return [line.rsplit(None, 1)[0] for line in stdout.splitlines() if " ± " in line]


@pytest.mark.slow
def test_resume_dir_reruns_only_the_trial_that_is_missing(tmp_path):
    script = ROOT / "tutorials" / "07_paper_magman_experiment.py"
    out = tmp_path / "run"
    run = lambda *args: subprocess.run([sys.executable, str(script), *args], capture_output=True,  # noqa: E731
                                       text=True, timeout=180, env=dict(os.environ, MPLBACKEND="Agg"))
    first = run("--fast", "--arms", "fine-tuned", "ddpg-alone", "--exploration", "0.5",
                "--workers", "1", "--out", str(out))
    assert first.returncode == 0, first.stderr[-2000:]
    kept = (out / "DDPG_alone" / "trial_0.json").read_text()
    lost = (out / "DDPG_alone" / "trial_1.json").read_text()
    os.remove(out / "DDPG_alone" / "trial_1.json")        # as if Ctrl-C came before it finished
    again = run("--resume", str(out), "--workers", "1")    # no other flag: the run's own
    assert again.returncode == 0, again.stderr[-2000:]
    assert "progress: 3 of 4 trials finished" not in again.stdout   # the last line is finish's
    assert "finished: 4 of 4 trials in " in again.stdout
    assert table_without_wall_times(again.stdout) == table_without_wall_times(first.stdout) != []
    assert (out / "DDPG_alone" / "trial_0.json").read_text() == kept            # loaded
    rerun = json.loads((out / "DDPG_alone" / "trial_1.json").read_text())
    assert rerun["returns"] == json.loads(lost)["returns"]                      # run again
    refused = run("--resume", str(out), "--trials", "5")
    assert refused.returncode == 2 and "drop --trials" in refused.stderr


@pytest.mark.slow
def test_the_switch_study_resumed_from_its_folder_gives_the_same_table(tmp_path):
    script = ROOT / "tutorials" / "09_when_to_switch.py"
    out = tmp_path / "study"
    run = lambda *args: subprocess.run([sys.executable, str(script), *args], capture_output=True,  # noqa: E731
                                       text=True, timeout=180, env=dict(os.environ, MPLBACKEND="Agg"))
    first = run("--fast", "--trials", "1", "--out", str(out))
    assert first.returncode == 0, first.stderr[-2000:]
    assert "finished: 11 of 11 branches in " in first.stdout
    before = (out / "cells.csv").read_text()
    os.remove(out / "switch_10__eps0_0_5__all" / "trial_0.json")
    again = run("--resume", str(out))
    assert again.returncode == 0, again.stderr[-2000:]
    without_wall = lambda text: [row.rsplit(",", 1)[0] for row in text.splitlines()]  # noqa: E731
    assert without_wall((out / "cells.csv").read_text()) == without_wall(before)
    assert "(10 finished before this session)" in again.stdout or \
        "finished: 11 of 11 branches" in again.stdout


def test_limit_model_step_is_the_envs_step_bit_for_bit():
    import gymnasium as gym
    import numpy as np
    from mini_drlcma.magman import X_MAX, X_MIN
    tutorial = load_tutorial("13_magman_limit_by_dynamic_programming")
    rng = np.random.default_rng(0)
    x = np.r_[rng.uniform(X_MIN, X_MAX, 300), X_MIN, X_MAX, 0.104]   # and off the track's ends
    v = np.r_[rng.uniform(-1.0, 1.0, 300), -0.5, 0.5, 1.0]
    actions = rng.uniform(-1.3, 1.3, (len(x), 4))                   # some clipped by the env
    x2, v2 = tutorial.model_step(x, v, tutorial.currents(actions))
    env = gym.make("mini_drlcma/Magman-v0").unwrapped
    for i in range(len(x)):
        env.reset(options={"true_state": (x[i], v[i])})
        env.step(actions[i])
        assert env.true_state == (x2[i], v2[i]), i
    assert (x2 == X_MIN).sum() >= 1 and (x2 == X_MAX).sum() >= 2   # the edges were reached


def test_limit_dp_value_and_controller_match_brute_force_on_four_steps():
    """On a 4-step horizon with 16 actions, every one of the 16⁴ action sequences enumerated
    with the model: the DP's V_0 at a node is within 5e-5 of the best sequence's return, and
    its greedy controller plays a sequence within 2e-6 of it (an off-by-one in time or a wrong
    max is off by a step's reward, 1e-3 to 3e-2)."""
    import itertools
    import numpy as np
    tutorial = load_tutorial("13_magman_limit_by_dynamic_programming")
    steps, actions, grid = 4, tutorial.action_set(2), tutorial.Grid(0.5)
    values = tutorial.solve(grid, actions, steps=steps)
    sequences = np.array(list(itertools.product(range(len(actions)), repeat=steps)))
    for x0, v0 in ((0.0, 0.0), (0.034, 0.05), (0.030, 0.2), (0.036, -0.01)):
        ix, iv = np.searchsorted(grid.x.nodes, x0), np.searchsorted(grid.v.nodes, v0)
        x0, v0 = grid.x.nodes[ix], grid.v.nodes[iv]                 # a node: no interpolation
        x, v = np.full(len(sequences), x0), np.full(len(sequences), v0)
        total = np.zeros(len(sequences))
        for t in range(steps):
            x, v = tutorial.model_step(x, v, tutorial.currents(actions[sequences[:, t]]))
            total -= np.abs(x - tutorial.TARGET)
        optimum = total.max()
        assert abs(values[0][ix * grid.shape[1] + iv] - optimum) < 5e-5, (x0, v0)
        x, v, played = np.array([x0]), np.array([v0]), 0.0
        for t in range(steps):
            _, x, v = tutorial.greedy(grid, values[t + 1], actions, x, v)
            played -= abs(x[0] - tutorial.TARGET)
        assert optimum - 2e-6 <= played <= optimum, (x0, v0, played, optimum)


@pytest.mark.slow
def test_limit_tutorial_fast_mode(tmp_path):
    import gymnasium as gym
    script = ROOT / "tutorials" / "13_magman_limit_by_dynamic_programming.py"
    done = subprocess.run([sys.executable, str(script), "--fast"], cwd=tmp_path,
                          env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]   # --fast checks the model, bit for bit
    assert done.stdout.count(" µm … ") == 3 and "the last refinement moved" in done.stdout
    saved = json.loads((tmp_path / "runs/tutorials/limit_fast/limit.json").read_text())
    assert len(saved["rows"]) == 3 and len(saved["actions_played"]) == 100
    # the sequence the best controller played, replayed open loop, gives its return
    env = gym.make("mini_drlcma/Magman-v0")
    env.reset(seed=0)
    replayed = sum(env.step(a)[1] for a in saved["actions_played"])
    assert replayed == saved["limit"]
