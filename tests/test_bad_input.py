"""Bad input and damaged files, at every script a class runs: one line naming the flag or
the file, exit code 2 (or non-zero), and nothing already written touched."""

import json
import os
import runpy
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mini_drlcma.__main__ import budget_warnings, config_from_args, main, parse_args

ROOT = Path(__file__).resolve().parent.parent
TUTORIALS = {p.name[:2]: p for p in (ROOT / "tutorials").glob("[01][0-9]_*.py")}
QUICK = ["--episodes", "8", "--switch-episode", "2", "--trials", "1", "--workers", "1",
         "--test-episodes", "1", "--quiet"]


def run_tutorial(number, args, monkeypatch, capsys):
    """Tutorial ``number`` run as a script with ``args``, in this process; (exit code,
    stderr)."""
    monkeypatch.setattr(sys, "argv", [TUTORIALS[number].name, *args])
    with pytest.raises(SystemExit) as stop:
        runpy.run_path(str(TUTORIALS[number]), run_name="__main__")
    return stop.value.code, capsys.readouterr().err


@pytest.mark.parametrize("number, args, message", [
    ("07", ["--fast", "--trials", "0"], "--trials must be at least 1, got 0"),
    ("07", ["--fast", "--trials", "-2"], "--trials must be at least 1, got -2"),
    ("07", ["--fast", "--workers", "0"], "--workers must be at least 1, got 0"),
    ("07", ["--fast", "--switch", "-5"], "--switch must be at least 0, got -5"),
    ("07", ["--fast", "--exploration", "-1"], "--exploration must be positive, got -1"),
    ("07", ["--fast", "--seed", "-1"], "--seed must be at least 0, got -1"),
    ("07", ["--fast", "--episodes", "0"], "--episodes must be at least 1, got 0"),
    ("07", ["--fast", "--episode", "10"], "unrecognized arguments: --episode 10"),
    ("09", ["--fast", "--trials", "0"], "--trials must be at least 1, got 0"),
    ("09", ["--fast", "--workers", "0"], "--workers must be at least 1, got 0"),
    ("10", ["--fast", "--seed", "-1"], "--seed must be at least 0, got -1"),
    ("08", ["--fast", "--env", "Nonsense-v0"], "unknown environment id 'Nonsense-v0'"),
    ("08", ["--fast", "--env", "CartPole-v1"], "--env must be a MinAtar id"),
    ("11", ["--frames", "1000"], "--frames must be at least 40000, got 1000"),
    ("11", ["--lab", "--frames", "100000"], "--frames not allowed with argument --lab"),
    ("11", ["--srl", "value=0"], "--srl: srl_value must be positive, got 0.0"),
    ("11", ["--srl", "reward=1,reward=5"], "--srl reward given twice"),
    ("13", ["--fast", "--lab"], "--lab not allowed with argument --fast"),
])
def test_a_tutorials_bad_flag_is_one_line_and_exit_2(number, args, message, monkeypatch,
                                                     capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    if number == "08":
        pytest.importorskip("minatar")
    code, err = run_tutorial(number, args, monkeypatch, capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ")
    assert message in err
    assert not list(tmp_path.iterdir())                 # nothing written


@pytest.mark.parametrize("number", ["01", "03", "04", "06", "07", "13"])
def test_out_naming_a_file_is_refused_before_the_run(number, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_file").write_text("mine")
    code, err = run_tutorial(number, ["--fast", "--out", "a_file"], monkeypatch, capsys)
    assert code == 2 and "--out a_file is a file, not a folder" in err
    assert (tmp_path / "a_file").read_text() == "mine"


def test_fast_never_writes_over_a_full_run(monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    full = tmp_path / "paper"
    full.mkdir()
    (full / "run.json").write_text(json.dumps({"kind": "tutorial 07", "fast": False}))
    (full / "experiment.json").write_text("results of hours")
    code, err = run_tutorial("07", ["--fast", "--out", "paper"], monkeypatch, capsys)
    assert code == 2 and "holds a run of tutorial 07" in err and "full run" not in err
    assert "choose another --out, e.g. " in err and "--fast --out paper_2" in err
    assert (full / "experiment.json").read_text() == "results of hours"
    code, err = run_tutorial("07", ["--out", "paper"], monkeypatch, capsys)   # nor a full run
    assert code == 2 and "choose another --out" in err


@pytest.mark.slow
def test_fast_writes_into_a_folder_of_its_own(monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["07", "--fast", "--workers", "1", "--arms", "ddpg-alone"])
    runpy.run_path(str(TUTORIALS["07"]), run_name="__main__")
    assert (tmp_path / "runs" / "tutorials" / "paper_fast" / "run.json").exists()
    assert not (tmp_path / "runs" / "paper").exists()


# --- files read back -------------------------------------------------------------------

@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished") / "run"
    assert main(QUICK + ["--out", str(out)]) == 0
    return out


def damaged_copy(finished_run, tmp_path, name, damage):
    """A copy of the finished run with file ``name`` damaged by ``damage(bytes) -> bytes``."""
    out = tmp_path / "run"
    out.mkdir()
    for f in finished_run.iterdir():
        (out / f.name).write_bytes(f.read_bytes())
    (out / name).write_bytes(damage((out / name).read_bytes()))
    return out


def truncate(data: bytes) -> bytes:
    return data[:len(data) // 2]


@pytest.mark.parametrize("name, damage, says", [
    ("config.json", truncate, "config.json: not a readable JSON file"),
    ("config.json", lambda d: json.dumps({"config": {}, "trials": 1}).encode(),
     "config.json: missing seed"),
    ("config.json", lambda d: json.dumps({"config": {"variant": "paper"}, "trials": 1,
                                          "seed": 0}).encode(),
     "config.json: not a configuration of this package"),
    ("trial_0.json", truncate, "trial_0.json: not a readable JSON file"),
    ("trial_0.json", lambda d: b'{"returns": [1.0]}', "trial_0.json: missing phases"),
    ("trial_0.policy.npz", truncate, "trial_0.policy.npz: not a readable policy file"),
])
def test_resume_of_a_damaged_run_names_the_file_and_touches_nothing(finished_run, tmp_path,
                                                                   capsys, name, damage, says):
    out = damaged_copy(finished_run, tmp_path, name, damage)
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    assert main(["--resume", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and says in err
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before


def test_resume_of_a_truncated_checkpoint_is_one_line(finished_run, tmp_path, capsys):
    out = damaged_copy(finished_run, tmp_path, "trial_0.json", lambda d: d)
    os.rename(out / "trial_0.json", out / "moved.json")    # the trial has not finished...
    (out / "trial_0.checkpoint.npz").write_bytes(b"PK\x03\x04 half a zip")   # ...its checkpoint
    assert main(["--resume", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trial_0.checkpoint.npz: not a readable checkpoint" in err


def test_a_finished_run_resumed_says_so_and_its_time_adds_up(finished_run, tmp_path, capsys):
    out = damaged_copy(finished_run, tmp_path, "config.json", lambda d: d)
    first = json.loads((out / "config.json").read_text())["wall_seconds"]
    trial_time = json.loads((out / "summary.json").read_text())["trials"][0]["wall_seconds"]
    assert 0 < trial_time <= first
    assert main(["--resume", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "trial 0: finished" in printed and "had finished: nothing to run" in printed
    total = json.loads((out / "config.json").read_text())["wall_seconds"]
    assert total >= first and f"{first:.1f} s of it before the resume" in printed


@pytest.mark.slow
@pytest.mark.parametrize("name, damage, says", [
    ("summary.json", truncate, "summary.json: not a readable JSON file"),
    ("episodes.csv", lambda d: d.split(b"\n")[0] + b"\n", "episodes.csv: no rows"),
    ("episodes.csv", lambda d: d[:d.index(b"\n") + 5], "episodes.csv: a row has too few"),
])
def test_replot_of_a_damaged_arm_is_one_line(tmp_path, capsys, monkeypatch, name, damage, says):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["07", "--fast", "--workers", "1", "--arms", "ddpg-alone",
                                      "--out", "r"])
    runpy.run_path(str(TUTORIALS["07"]), run_name="__main__")
    capsys.readouterr()
    arm = tmp_path / "r" / "DDPG_alone"
    (arm / name).write_bytes(damage((arm / name).read_bytes()))
    code, err = run_tutorial("07", ["--fast", "--arms", "ddpg-alone", "--out", "r", "--replot"],
                             monkeypatch, capsys)
    assert code == 2 and err.count("\n") == 1 and says in err


# --- Ctrl-C and SIGTERM leave no process behind ----------------------------------------

def process_tree(pid: int) -> list:
    """``pid`` and all its descendants, read from /proc."""
    children = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            children.setdefault(int(stat.rsplit(")", 1)[1].split()[1]), []).append(int(entry))
    tree, todo = [], [pid]
    while todo:
        p = todo.pop()
        tree.append(p)
        todo += children.get(p, [])
    return tree


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("trials, stop", [("1", signal.SIGINT), ("2", signal.SIGINT),
                                          ("1", signal.SIGTERM)])
def test_an_interrupted_run_leaves_no_process_alive(tmp_path, trials, stop):
    # Ctrl-C as in a terminal, also when this suite runs in the background (which ignores it)
    run = subprocess.Popen(
        [sys.executable, "-m", "mini_drlcma", "--episodes", "120", "--switch-episode", "20",
         "--trials", trials, "--test-episodes", "5", "--out", str(tmp_path / "run")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in run.stdout:                              # wait until CMA-ES runs
        if "| cmaes |" in line:
            break
    tree = process_tree(run.pid)
    assert len(tree) >= 3                                # the run, its workers (and a tracker)
    if stop == signal.SIGINT:
        os.killpg(run.pid, stop)                         # Ctrl-C: the whole process group
    else:
        os.kill(run.pid, stop)                           # `kill`: the main process only
    deadline = time.monotonic() + 5
    while any(alive(p) for p in tree) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [p for p in tree if alive(p)]
    run.kill()
    assert left == [], f"{len(left)} of the run's {len(tree)} processes alive after 5 s"
    assert run.wait() == 130


def ignores_ctrl_c(pid: int) -> bool:
    """Whether process ``pid`` ignores SIGINT (a worker, once its pool's initializer ran)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    ignored = int(next(ln for ln in status.splitlines() if ln.startswith("SigIgn:")).split()[1], 16)
    return bool(ignored & (1 << (signal.SIGINT - 1)))


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("number, args, stop", [
    ("07", ["--lab", "--trials", "1", "--workers", "1"], signal.SIGINT),
    ("07", ["--lab", "--trials", "1", "--workers", "1"], signal.SIGTERM),
    ("09", ["--lab", "--trials", "1", "--workers", "1"], signal.SIGINT),
    ("12", ["--lab"], signal.SIGINT)], ids=["07-ctrl-c", "07-kill", "09-ctrl-c", "12-ctrl-c"])
def test_an_interrupted_tutorial_says_how_to_continue_in_one_line(tmp_path, number, args, stop):
    # the test fails on a tutorial that prints a traceback or leaves a worker running
    out = tmp_path / "run"
    run = subprocess.Popen([sys.executable, str(TUTORIALS[number]), *args, "--out", str(out)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True,
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60                     # until its workers run (and ignore ^C)
    while time.monotonic() < deadline:
        workers = process_tree(run.pid)[1:]
        if len(workers) >= 2 and all(ignores_ctrl_c(p) for p in workers):
            break
        time.sleep(0.1)
    tree = process_tree(run.pid)
    if stop == signal.SIGINT:
        os.killpg(run.pid, stop)                         # Ctrl-C: the whole process group
    else:
        os.kill(run.pid, stop)                           # `kill`: the main process only
    _, err = run.communicate(timeout=30)
    deadline = time.monotonic() + 5
    while any(alive(p) for p in tree) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [p for p in tree if alive(p)]
    assert left == [], f"{len(left)} of the run's {len(tree)} processes alive after 5 s"
    assert run.returncode == 130 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("interrupted after ") and f"kept in {out}; continue with: " \
        f"python {TUTORIALS[number]} --resume {out}" in lines[0]


@pytest.mark.slow
def test_ctrl_c_in_a_tutorial_that_cannot_continue_says_so_in_one_line(tmp_path):
    # tutorial 06 trains in its own process (Ctrl-C lands in the physics or in NumPy)
    run = subprocess.Popen([sys.executable, str(TUTORIALS["06"]), "--out", str(tmp_path)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True,
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in run.stdout:                              # wait until CMA-ES runs
        if "switch after" in line:
            break
    os.killpg(run.pid, signal.SIGINT)
    _, err = run.communicate(timeout=30)
    assert run.returncode == 130 and "Traceback" not in err and "Exception" not in err
    assert err.strip().count("\n") == 0 and "this script cannot continue a run, so its DDPG " \
        f"and CMA-ES episodes so far cannot be kept; run it again with: python " \
        f"{TUTORIALS['06']} --out {tmp_path}" in err


def test_a_budget_with_no_room_for_cmaes_says_so_before_it_runs(tmp_path, capsys):
    assert main(["--episodes", "12", "--switch-episode", "7", "--trials", "1", "--workers", "1",
                 "--test-episodes", "1", "--quiet", "--out", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err
    assert "leaves 5 episodes after the switch, fewer than one CMA-ES generation (λ·K = 29)" in err
    def warned(*argv):
        return budget_warnings(config_from_args(parse_args(list(argv))))
    assert "fewer than one CMA-ES generation (λ·K = 29)" in warned("--episodes", "78")[0]
    assert warned("--episodes", "79") == []                  # 50 + 29: one generation fits


def test_resume_with_other_settings_is_refused_and_names_the_difference(tmp_path, capsys):
    from mini_drlcma.study.cli import Parser
    from mini_drlcma.study.folders import refuse_other_run
    parser, out = Parser(prog="t"), str(tmp_path / "run")
    settings = {"seed": 0, "cells": {"switch 10": {"dqn": {"srl_reward": 1.0}, "budget": [1, 2]}}}
    refuse_other_run(parser, out, "tutorial 11", False, settings=settings)
    refuse_other_run(parser, out, "tutorial 11", False, True, settings)    # the same: resumes
    other = {"seed": 0, "cells": {"switch 10": {"dqn": {"srl_reward": 5.0}, "budget": [1, 2]}}}
    with pytest.raises(SystemExit) as stop:
        refuse_other_run(parser, out, "tutorial 11", False, True, other)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1
    assert "other settings (cells.switch 10.dqn.srl_reward: 1.0, now 5.0)" in err
    with pytest.raises(SystemExit):
        refuse_other_run(parser, out, "tutorial 11", False, True, dict(settings, seed=1))
    assert "(seed: 0, now 1)" in capsys.readouterr().err


def test_a_run_marked_before_settings_were_recorded_still_resumes(tmp_path):
    from mini_drlcma.study.cli import Parser
    from mini_drlcma.study.folders import RUN_MARKER, refuse_other_run
    (tmp_path / RUN_MARKER).write_text(json.dumps({"kind": "tutorial 10", "fast": False}))
    refuse_other_run(Parser(prog="t"), str(tmp_path), "tutorial 10", False, True, {"seed": 0})
    assert json.loads((tmp_path / RUN_MARKER).read_text())["settings"] == {"seed": 0}
