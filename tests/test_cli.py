"""What a new user meets at the command line: files a run leaves, errors, help, Ctrl-C,
and the same numbers however a trial is launched."""

import json
import os
from dataclasses import replace
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mini_drlcma.__main__ import main, parse_args
from mini_drlcma.ddpg import DDPGConfig
from mini_drlcma.evaluate import rollout
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.finetune import Trial, make_env
from mini_drlcma.study.runtime import run_trial, save_checkpoint
from trial_steps import run_to_switch
from mini_drlcma.study.results import load_policy, save_policy
from mini_drlcma.policy import Policy

QUICK = ["--episodes", "12", "--switch-episode", "3", "--test-episodes", "1", "--trials", "1",
         "--workers", "1", "--quiet", "--head-layers", "1"]


@pytest.mark.slow
def test_a_finished_run_leaves_small_files_and_a_loadable_policy(tmp_path):
    out = tmp_path / "run"
    assert main(QUICK + ["--out", str(out)]) == 0
    names = sorted(os.listdir(out))
    assert not [n for n in names if "checkpoint" in n]           # removed when the trial ends
    assert {"trial_0.json", "trial_0.policy.npz", "episodes.csv", "summary.json",
            "config.json"} <= set(names)
    for name in names:
        assert os.path.getsize(out / name) < 1_000_000, name
    policy = load_policy(out / "trial_0.policy.npz")
    env = make_env(FinetuneConfig())
    summary = json.loads((out / "summary.json").read_text())
    assert rollout(env, policy.act, 0) == pytest.approx(summary["trials"][0]["test_mean"])


@pytest.mark.slow
def test_drl_alone_saves_its_best_policy_and_says_what_runs(tmp_path, capsys):
    out = tmp_path / "drl"
    assert main(QUICK[:2] + ["--switch-episode", "50"] + QUICK[4:] + ["--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith("DDPG alone on")
    assert (out / "trial_0.policy.npz").exists()


@pytest.mark.slow
def test_resume_keeps_finished_trials(tmp_path):
    out = tmp_path / "r"
    assert main(QUICK + ["--out", str(out)]) == 0
    before = (out / "trial_0.json").read_text()
    assert main(["--resume", str(out), "--quiet"]) == 0
    assert (out / "trial_0.json").read_text() == before


@pytest.mark.parametrize("extra, message", [
    (["--head-layers", "7"], "--head-layers must be 1..3"),
    (["--env", "Magman-v0"], "did you mean 'mini_drlcma/Magman-v0'"),
    (["--test-episodes", "-1"], "--test-episodes must be at least 1, got -1"),
    (["--switch-episode", "-2"], "--switch-episode must be at least 0, got -2"),
    (["--cmaes-episodes", "-1"], "--cmaes-episodes must be at least 0, got -1"),
    (["--cmaes-frames", "0"], "--cmaes-frames must be at least 1, got 0"),
    (["--cmaes-frames", "500", "--cmaes-episodes", "9"], "give one CMA-ES budget, not both"),
])
def test_options_are_checked_before_any_work_and_name_the_flag(tmp_path, capsys, extra,
                                                                message):
    out = tmp_path / "x"
    assert main(QUICK + extra + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {err[7:]}" and err.count("\n") == 1   # one line
    assert message in err
    assert not out.exists()                                        # nothing written


@pytest.mark.parametrize("where", ["below_a_file", "/proc/mini_drlcma_cannot_write_here"])
def test_out_where_nothing_can_be_written_is_one_line(tmp_path, capsys, where):
    (tmp_path / "f").write_text("")
    out = str(tmp_path / "f" / "sub") if where == "below_a_file" else where
    assert main(QUICK + ["--out", out]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --out {out}: cannot write there") and err.count("\n") == 1


def test_dask_without_the_extra_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)   # as if the extra were missing
    out = tmp_path / "d"
    assert main(QUICK + ["--dask", "tcp://127.0.0.1:1", "--out", str(out)]) == 2
    assert "--dask needs the dask extra: pip install" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_resume_refuses_flags_that_would_change_the_run(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(QUICK + ["--out", str(out)]) == 0
    capsys.readouterr()                    # its warnings (a tiny budget) are not the resume's
    before = (out / "episodes.csv").read_text()
    assert main(["--resume", str(out), "--trials", "5", "--episodes", "100"]) == 2
    err = capsys.readouterr().err
    assert "drop --episodes, --trials" in err and err.count("\n") == 1
    assert (out / "episodes.csv").read_text() == before
    assert main(["--resume", str(out), "--quiet", "--workers", "2"]) == 0   # how it runs may change


def test_interrupt_and_resume_say_which_generation_each_trial_resumes_from(tmp_path, capsys):
    from mini_drlcma.__main__ import report_interrupt
    from mini_drlcma.study.experiment import trial_files
    cfg = FinetuneConfig(episodes=2 + 6 * 4, switch_episode=2, popsize=6, test_episodes=1,
                         env_kwargs=(("max_seconds", 0.1),),
                         ddpg=DDPGConfig(hidden=(8, 8)))
    t = Trial(cfg, seed=0)
    run_to_switch(t)
    for _ in range(3):
        t.run_generation()
    save_checkpoint(t, trial_files(tmp_path, 1)["checkpoint"], 1.0)
    (tmp_path / "trial_0.json").write_text("{}")
    report_interrupt(str(tmp_path), 3, 12.0)
    err = capsys.readouterr().err
    assert "trial 0: finished" in err
    assert "trial 1: resumes from its checkpoint at CMA-ES generation 3" in err
    assert "trial 2: starts from the beginning" in err
    assert "the others" not in err and f"--resume {tmp_path}" in err


def strict_json(text):
    """json.loads that refuses NaN and Infinity (not JSON), as strict parsers do."""
    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")
    return json.loads(text, parse_constant=refuse)


@pytest.mark.slow
def test_result_files_are_strict_json_and_read_back(tmp_path):
    from mini_drlcma.study.results import load_result
    out = tmp_path / "j"
    assert main(QUICK + ["--switch-episode", "50", "--out", str(out)]) == 0  # DRL alone: σ₀ NaN
    for name in ("summary.json", "trial_0.json", "config.json"):
        strict_json((out / name).read_text())
    summary = strict_json((out / "summary.json").read_text())
    assert summary["trials"][0]["sigma0"] is None and summary["trials"][0]["distill_agreement"] is None
    back = load_result(out / "trial_0")
    assert np.isnan(back.sigma0) and np.isnan(back.distill_agreement)


@pytest.mark.slow
def test_every_file_of_a_run_gets_the_umask_mode(tmp_path):
    old = os.umask(0o022)
    try:
        out = tmp_path / "m"
        assert main(QUICK + ["--out", str(out)]) == 0
        cfg = FinetuneConfig(episodes=8, switch_episode=2, popsize=6, test_episodes=1,
                             env_kwargs=(("max_seconds", 0.1),), ddpg=DDPGConfig(hidden=(8, 8)))
        run_trial(cfg, 0, checkpoint=str(out / "c.npz"))
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in out.iterdir()}
    assert modes and set(modes.values()) == {0o644}, modes


def test_out_naming_a_file_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    assert main(QUICK + ["--out", str(tmp_path / "f")]) == 2
    assert "is a file" in capsys.readouterr().err


def test_help_shows_defaults_without_rest_markup(capsys):
    with pytest.raises(SystemExit):
        parse_args(["--help"])
    text = " ".join(capsys.readouterr().out.split()).replace("- ", "-")  # argparse wraps at "-"
    assert "``" not in text
    assert "(default: 100)" in text and "greedy test episodes" in text
    assert "paper, released-code" in text


@pytest.mark.slow
def test_progress_lines_name_the_trial_and_the_sigma(tmp_path, capfd):
    args = ["--episodes", str(6 + 20), "--switch-episode", "6", "--test-episodes", "1",
            "--trials", "1", "--workers", "1", "--head-layers", "1", "--out", str(tmp_path / "p")]
    assert main(args) == 0
    lines = [ln for ln in capfd.readouterr().out.splitlines() if ln.startswith("trial 0 |")]
    assert lines and not any("inf" in ln for ln in lines)
    drl = [ln for ln in lines if "| drl |" in ln]
    warmup = [ln for ln in drl if "warm-up" in ln]
    # 500 random warm-up steps: episodes 1-5 of 100 steps, which play no parameter noise
    assert len(warmup) == 5 and all(ln.endswith("| warm-up (random actions)") for ln in warmup)
    assert drl[:5] == warmup and all("best" in ln and "noise sigma" in ln for ln in drl[5:])
    assert any("| cmaes |" in ln and "step size" in ln for ln in lines)


def test_the_best_training_return_leaves_out_the_warm_up(tmp_path, capsys):
    # 10 episodes of DDPG alone: episodes 1-5 are random warm-up, one of which (-1.9671)
    # beats every episode after it; θ*, the tested policy, scored -2.9597 in training
    out = tmp_path / "w"
    assert main(["--episodes", "10", "--switch-episode", "50", "--trials", "1", "--workers",
                 "1", "--test-episodes", "1", "--quiet", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    row = json.loads((out / "summary.json").read_text())["trials"][0]
    assert row["warmup_episodes"] == 5 and row["best_training_return"] == pytest.approx(-2.9597,
                                                                                        abs=1e-4)
    assert "    0               -2.9597      -2.9597 ± 0.0000" in printed
    assert "the best episode after the warm-up (the first 5 episodes play random actions)" in \
        printed
    assert "for reference: the best Magman return known is -0.3229" in printed
    assert "progress:" not in printed and "finished:" not in printed     # --quiet


def test_the_table_says_why_fewer_episodes_than_the_budget_were_played():
    from mini_drlcma.__main__ import table_notes
    from mini_drlcma.finetune import TrialResult
    cfg = FinetuneConfig(episodes=1000, switch_episode=50)
    played = TrialResult(returns=[-1.0] * 978, phases=["drl"] * 50 + ["cmaes"] * 928,
                         drl_frames=[100 * (e + 1) for e in range(50)], cmaes_frames=[0] * 32)
    rows = [{"warmup_episodes": 5}]
    notes = table_notes(cfg, [played, played], rows)
    assert "episodes: 978 of the 1000 played, 50 DDPG episodes, then 32 whole CMA-ES " \
           "generations of λ·K = 29 (928); the 22 left could not hold another generation" in notes
    alone = TrialResult(returns=[-1.0] * 987, phases=["cmaes"] * 987, cmaes_frames=[0] * 34)
    notes = table_notes(replace(cfg, switch_episode=0), [alone], [{"warmup_episodes": 0}])
    assert "episodes: 987 of the 1000 played, 1 episode to calibrate σ₀, then 34 whole CMA-ES " \
           "generations of λ·K = 29 (986); the 13 left could not hold another generation" in notes
    assert not any("warm-up" in note for note in notes)


def test_stopping_criteria_are_reported_once():
    cfg = FinetuneConfig(episodes=40, switch_episode=2, popsize=6, test_episodes=1,
                         env_kwargs=(("max_seconds", 0.1),), ddpg=DDPGConfig(hidden=(8, 8)))
    lines = []
    t = Trial(cfg, seed=0, log=lines.append)
    run_to_switch(t)
    t.es.options["maxfevals"] = 1
    while t.generation_fits():
        t.run_generation()
    assert sum("stopping criteria fired" in ln for ln in lines) == 1


def children_of(pid):
    """The pids of the running processes whose parent is ``pid`` (Linux /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def running(pid):
    """Whether process ``pid`` exists and is not a zombie waiting to be reaped."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "kill"])
@pytest.mark.slow
def test_ctrl_c_or_kill_says_how_to_resume_and_stops_the_workers(tmp_path, sig):
    out = tmp_path / "c"
    # as from a terminal: Ctrl-C's default action (a test runner's worker may ignore SIGINT,
    # and an ignored signal stays ignored in the processes it starts)
    proc = subprocess.Popen([sys.executable, "-m", "mini_drlcma", "--trials", "1", "--workers",
                             "1", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 30
    while time.time() < deadline and "episode 3 " not in (proc.stdout.readline() or ""):
        pass
    workers = children_of(proc.pid)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert f"--resume {out}" in err and "Traceback" not in err
    deadline = time.time() + 10
    while time.time() < deadline and any(running(pid) for pid in workers):
        time.sleep(0.2)
    assert workers and not [pid for pid in workers if running(pid)]   # no orphan keeps running


def cmaes_digest_of(tmp_path, name, trials, workers):
    out = tmp_path / name
    args = ["--episodes", str(1 + 29), "--switch-episode", "1", "--test-episodes", "1",
            "--quiet"]  # one DRL episode, one generation of λ = 29 at n = 4868
    assert main(args + ["--trials", str(trials), "--workers", str(workers), "--out", str(out)]) == 0
    return json.loads((out / "summary.json").read_text())["trials"][0]["cmaes_sha256"]


@pytest.mark.slow
def test_same_numbers_wherever_the_trial_runs(tmp_path):
    # n = 4868: CMA-ES's covariance update is a BLAS product that rounds differently with
    # 1 and 2 threads; every trial runs in a one-thread worker, however it was launched
    alone = cmaes_digest_of(tmp_path, "a", trials=1, workers=1)
    assert alone and alone == cmaes_digest_of(tmp_path, "b", trials=2, workers=2)


def test_same_seed_same_digest_and_another_seed_differs():
    cfg = FinetuneConfig(episodes=8, switch_episode=2, popsize=6, test_episodes=1,
                         env_kwargs=(("max_seconds", 0.1),), ddpg=DDPGConfig(hidden=(8, 8)))
    a, b, c = run_trial(cfg, 0), run_trial(cfg, 0), run_trial(cfg, 1)
    assert a.cmaes_sha256 == b.cmaes_sha256 != c.cmaes_sha256
    assert np.isfinite(a.test_mean)


@pytest.mark.slow
def test_a_run_on_a_dask_local_cluster_writes_the_process_pools_csv(tmp_path):
    distributed = pytest.importorskip("distributed")
    from mini_drlcma.study.experiment import make_pool
    args = ["--episodes", "30", "--switch-episode", "3", "--test-episodes", "1", "--trials", "2",
            "--quiet", "--head-layers", "1"]
    assert main(args + ["--workers", "2", "--out", str(tmp_path / "pool")]) == 0
    make_pool(1).shutdown()  # sets one BLAS thread in the environment the workers inherit
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert main(args + ["--dask", cluster.scheduler_address,
                            "--out", str(tmp_path / "dask")]) == 0
    assert (tmp_path / "dask" / "episodes.csv").read_text() == \
        (tmp_path / "pool" / "episodes.csv").read_text()


@pytest.mark.slow
def test_a_cmaes_budget_in_frames_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "frames"
    args = ["--episodes", "1000", "--switch-episode", "3", "--cmaes-frames", "250",
            "--test-episodes", "1", "--trials", "1", "--workers", "1", "--quiet",
            "--out", str(out)]
    assert main(args) == 0
    assert "CMA-ES(sigma_a0 = 0.5, 250 frames)" in capsys.readouterr().out
    result = json.loads((out / "trial_0.json").read_text())
    # Magman's episodes are 100 frames: λ = 29 candidates play 2900 frames, one generation
    assert result["cmaes_frames"] == [2900] and result["phases"].count("cmaes") == 29
