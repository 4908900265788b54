"""What a long run says while it runs and when it is stopped, and how --resume DIR finds
the run's flags: the progress lines (on a clock the test moves), Ctrl-C's one line, the
refusals that name a command."""

import json
import sys
from concurrent.futures import Future

import pytest

from mini_drlcma.study import progress as progress_module
from mini_drlcma.study.cli import Parser, at_least
from mini_drlcma.study.folders import (RUN_MARKER, add_run_flags, describe_run, parse_run_args,
                                       refuse_other_run, split_flags)
from mini_drlcma.study.progress import Progress, WallClock, duration, stop_cleanly, wait_showing


class Clock:
    """A clock that moves only when the test says so."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def finish_trial(folder, t):
    (folder / f"trial_{t}.json").write_text("{}")


def progress_of(tmp_path, arms=2, trials=2, **kwargs):
    folders = [tmp_path / f"arm{a}" for a in range(arms)]
    for folder in folders:
        folder.mkdir(parents=True, exist_ok=True)
    clock, lines = Clock(), []
    made = Progress("trials", folders, trials, str(tmp_path), clock=clock, say=lines.append,
                    **kwargs)
    return made, folders, clock, lines


def test_durations_read_as_a_clock():
    assert [duration(s) for s in (0, 41.4, 59.6, 725, 3723)] == \
        ["0:00", "0:41", "1:00", "12:05", "1:02:03"]


def test_a_line_at_least_every_30_s_and_when_a_trial_finishes(tmp_path):
    progress, folders, clock, lines = progress_of(tmp_path)
    clock.now += 28
    progress.update()
    assert lines == []                                  # nothing new, 28 s: silent
    clock.now += 1
    progress.update()
    assert lines == ["progress: 0 of 4 trials finished, 0:29 elapsed"]   # no estimate yet
    clock.now += 11
    finish_trial(folders[0], 0)                         # at 40 s: one trial, three to go
    progress.update()
    assert lines[-1] == "progress: 1 of 4 trials finished, 0:40 elapsed, about 2:00 left"
    clock.now += 10
    progress.update()
    assert len(lines) == 2                              # 10 s after the last line: silent
    clock.now += 40                                     # at 90 s: trial 2 has run 50 s, not 40
    progress.update()
    assert lines[-1] == ("progress: 1 of 4 trials finished, 1:30 elapsed, more than 1:20 left "
                         "(the running trials take longer than the 0:40 of those finished)")
    clock.now += 10
    finish_trial(folders[1], 1)
    finish_trial(folders[1], 0)
    finish_trial(folders[0], 1)
    progress.update()
    assert len(lines) == 3                              # all finished: the last line is finish's
    progress.finish()
    assert lines[-1] == "finished: 4 of 4 trials in 1:40"


def test_a_resumed_run_estimates_from_this_sessions_trials_only(tmp_path):
    folders = [tmp_path / "arm0"]
    folders[0].mkdir()
    for t in (0, 1):                                    # finished before the resume
        finish_trial(folders[0], t)
    clock, lines = Clock(), []
    progress = Progress("trials", folders, 4, str(tmp_path), clock=clock, say=lines.append)
    clock.now += 60
    finish_trial(folders[0], 2)
    progress.update()
    assert lines == ["progress: 3 of 4 trials finished, 1:00 elapsed (2 finished before this "
                     "session), about 1:00 left"]


def test_the_time_left_counts_the_trials_running_beside_each_other(tmp_path):
    # 2 trials on 2 workers: when the first ends, the second, started with it, is nearly done
    progress, folders, clock, lines = progress_of(tmp_path, arms=1, at_once=2)
    clock.now += 123
    finish_trial(folders[0], 0)
    progress.update()
    assert lines == ["progress: 1 of 2 trials finished, 2:03 elapsed, about 0:00 left"]
    # 6 trials on 2 workers, two finished after 60 and 62 s: two running, two waiting
    progress, folders, clock, lines = progress_of(tmp_path / "six", arms=3, at_once=2)
    clock.now += 60
    finish_trial(folders[0], 0)
    progress.update()
    clock.now += 2
    finish_trial(folders[0], 1)
    progress.update()
    assert lines[-1] == "progress: 2 of 6 trials finished, 1:02 elapsed, about 2:02 left"
    clock.now += 90                   # the two running now take longer than the first two
    progress.update()
    assert lines[-1] == ("progress: 2 of 6 trials finished, 2:32 elapsed, more than 1:01 left "
                         "(the running trials take longer than the 1:01 of those finished)")


def test_quiet_prints_nothing(tmp_path):
    progress, folders, clock, lines = progress_of(tmp_path, quiet=True)
    clock.now += 100
    finish_trial(folders[0], 0)
    progress.update()
    progress.finish()
    assert lines == []


def test_waiting_for_workers_updates_the_progress(monkeypatch):
    monkeypatch.setattr(progress_module, "POLL", 0.01)
    future = Future()

    class Counting:                      # a Progress stand-in: the worker finishes at the 3rd look
        looks = 0

        def update(self):
            self.looks += 1
            if self.looks == 3:
                future.set_result(None)
    counting = Counting()
    wait_showing([future], counting)
    assert counting.looks == 4 and future.done()      # 3 while it ran, 1 after it finished


def test_ctrl_c_is_one_line_with_what_is_kept_and_the_command(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["tutorials/07_paper_magman_experiment.py", "--lab"])
    progress, folders, clock, _ = progress_of(tmp_path)
    finish_trial(folders[0], 0)
    (folders[1] / "trial_0.checkpoint.npz").write_bytes(b"")
    clock.now += 83

    def interrupted_run():
        raise KeyboardInterrupt
    with pytest.raises(SystemExit) as stop:
        stop_cleanly(interrupted_run)
    assert stop.value.code == 130
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0
    assert err.strip() == (f"interrupted after 1:23: 1 of 4 trials finished and 1 checkpoint of "
                           f"unfinished ones, kept in {tmp_path}; continue with: python "
                           f"tutorials/07_paper_magman_experiment.py --resume {tmp_path}")


def test_ctrl_c_of_a_script_that_cannot_continue_says_what_is_lost(monkeypatch, capsys):
    monkeypatch.setattr(progress_module.Progress, "current", None)
    monkeypatch.setattr(sys, "argv", ["tutorials/04_ddpg_param_noise.py", "--fast"])

    def interrupted_run():
        raise KeyboardInterrupt
    with pytest.raises(SystemExit) as stop:
        stop_cleanly(interrupted_run, lost="its DDPG episodes so far")
    assert stop.value.code == 130
    err = capsys.readouterr().err.strip()
    assert err.startswith("interrupted after 0:00: this script cannot continue a run, so its "
                          "DDPG episodes so far cannot be kept; run it again with: python "
                          "tutorials/04_ddpg_param_noise.py --fast") and "\n" not in err
    stop_cleanly(lambda: None)                           # a run that ends: no exit of its own


def test_the_wall_clock_adds_up_over_sessions(tmp_path):
    with WallClock(str(tmp_path)) as first:
        pass
    (tmp_path / "wall_seconds.json").write_text(json.dumps({"wall_seconds": 100.0}))
    with pytest.raises(KeyboardInterrupt):
        with WallClock(str(tmp_path)):                  # an interrupted session is kept
            raise KeyboardInterrupt
    again = json.loads((tmp_path / "wall_seconds.json").read_text())["wall_seconds"]
    with WallClock(str(tmp_path)) as last:
        pass
    assert first.seconds < 100 <= again <= last.seconds


# --- --resume DIR ----------------------------------------------------------------------

def tutorial_parser():
    parser = Parser(prog="tutorial")
    parser.add_argument("--trials", type=at_least(1), default=5)
    parser.add_argument("--workers", type=at_least(1), default=2)
    parser.add_argument("--seed", type=at_least(0), default=0)
    parser.add_argument("--out", default=None)
    parser.add_argument("--lab", action="store_true")
    add_run_flags(parser)
    return parser


def test_the_flags_a_run_records_leave_out_where_and_how_it_runs():
    assert split_flags(["--lab", "--out", "d", "--workers", "1", "--seed", "3", "--quiet",
                        "--resume"]) == (["--lab", "--seed", "3"], ["--workers", "1", "--quiet"])
    assert split_flags(["--resume", "d", "--trials=2"]) == (["--trials=2"], [])


def test_resume_dir_runs_with_the_flags_the_run_recorded(tmp_path, monkeypatch, capsys):
    parser, out = tutorial_parser(), str(tmp_path / "run")
    (tmp_path / "main").mkdir()
    (tmp_path / "main" / "config.json").write_text("{}")          # the main job's folder
    monkeypatch.setattr(sys, "argv", ["tutorials/09_when_to_switch.py"])
    started = parse_run_args(parser, ["--lab", "--seed", "3", "--out", out])
    assert (started.resume, started.flags) == (False, ["--lab", "--seed", "3"])
    refuse_other_run(parser, out, "tutorial 09", False, settings={"seed": 3},
                     flags=started.flags, units=(4, "branches"))
    again = parse_run_args(parser, ["--resume", out, "--workers", "1"])
    assert (again.lab, again.seed, again.workers, again.out, again.resume) == \
        (True, 3, 1, out, True)
    assert parse_run_args(parser, ["--resume", out, "--lab"]).seed == 3   # a flag repeated
    for argv, says in ((["--resume", out, "--trials", "9"], "drop --trials"),
                       (["--resume", out, "--out", "other"], "drop --out"),
                       (["--resume", str(tmp_path / "none")],
                        "start one with: python tutorials/09_when_to_switch.py --out"),
                       (["--resume", str(tmp_path / "main")],
                        "holds a run of the main job, not of this script: continue it with: "
                        "python -m mini_drlcma --resume")):
        with pytest.raises(SystemExit) as stop:
            parse_run_args(parser, argv)
        err = capsys.readouterr().err
        assert stop.value.code == 2 and err.count("\n") == 1 and says in err, err
    monkeypatch.setattr(sys, "argv", ["tutorials/12_tighter_combinations.py"])   # another script
    with pytest.raises(SystemExit):
        parse_run_args(parser, ["--resume", out])
    assert f"--resume {out} holds a --lab run of tutorial 09 with --seed 3 (0 of 4 branches " \
           f"finished): continue it with: python tutorials/09_when_to_switch.py --resume {out}" \
           in capsys.readouterr().err
    monkeypatch.setattr(sys, "argv", ["tutorials/09_when_to_switch.py"])
    bare = parse_run_args(parser, ["--lab", "--seed", "3", "--resume", "--out", out])
    assert (bare.resume, bare.out, bare.flags) == (True, out, ["--lab", "--seed", "3"])


def test_a_folder_is_described_by_what_it_holds(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["tutorials/09_when_to_switch.py"])
    refuse_other_run(Parser(prog="t"), str(tmp_path), "tutorial 09 (paper)", False,
                     settings={}, flags=["--lab"], units=(6, "branches"))
    (tmp_path / "cell").mkdir()
    for name in ("trial_0.json", "trial_1.json", "trial_1.policy.npz", "trial_2.checkpoint.npz"):
        (tmp_path / "cell" / name).write_text("")
    held = json.loads((tmp_path / RUN_MARKER).read_text())
    assert describe_run(held, str(tmp_path)) == \
        "a --lab run of tutorial 09 (2 of 6 branches finished)"
    assert describe_run({"kind": "tutorial 07 (full)", "fast": False}, str(tmp_path)) == \
        "a run of tutorial 07 (full)"                   # a run.json from before the flags


def test_a_full_run_started_again_is_refused_with_the_command_that_continues_it(
        tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["tutorials/12_tighter_combinations.py"])
    parser, out = Parser(prog="t"), str(tmp_path)
    refuse_other_run(parser, out, "tutorial 12", False, settings={}, flags=["--trials", "3"],
                     units=(15, "trials"))
    with pytest.raises(SystemExit):
        refuse_other_run(parser, out, "tutorial 12", False, settings={}, flags=["--trials", "3"])
    err = capsys.readouterr().err
    assert (f"holds a run of tutorial 12 with --trials 3 (0 of 15 trials finished): continue it "
            f"with: python tutorials/12_tighter_combinations.py --resume {out}, or choose "
            f"another --out, e.g. python tutorials/12_tighter_combinations.py --trials 3 --out "
            f"{out}_2") in err
