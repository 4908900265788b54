"""How a long run reports itself: how far it is, its wall time over sessions, and Ctrl-C.

- :class:`Progress`: "progress: 3 of 10 trials finished, 2:05 elapsed, about 4:10 left",
  printed when a unit (a trial, a branch) finishes and at least every
  :data:`EVERY` seconds in between, and at the end the run's total time. It
  counts the units by their result files, so the units that workers finish
  are seen from the main process without any message between them.
- :func:`wait_showing`: waits for worker futures, updating a Progress meanwhile.
- :func:`stop_cleanly`: runs a script's ``main``; Ctrl-C or SIGTERM end it with one
  line (what is kept, the command that continues) and exit code 130.
- :class:`WallClock`: a run's wall seconds over all its sessions (``--resume``).
"""

from __future__ import annotations

import concurrent.futures
import glob
import json
import os
import signal
import sys
import time

from .cli import command, read_json, write_text

POLL = 1.0      # seconds between two looks at the result files
EVERY = 29.0    # seconds after a line, the next is due: with POLL, at most 30 s apart


def duration(seconds: float) -> str:
    """"0:41", "12:05" or "1:02:03" (hours, minutes, seconds)."""
    minutes, secs = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


def finished_units(folders, trials: int) -> int:
    """How many of trials 0 … ``trials`` − 1 have a result file in each of ``folders``."""
    return sum(os.path.exists(os.path.join(folder, f"trial_{t}.json"))
               for folder in folders for t in range(trials))


class Progress:
    """The units (``unit``: "trials", "branches") of a run: trials 0 … ``trials`` − 1
    in each of ``folders``, a unit finished when its result file is there; ``out``:
    the run's folder; ``at_once``: how many units run at the same time (the
    workers). ``quiet``: print nothing.

    The time left is estimated once a unit has finished in this session
    (:meth:`time_left`)."""

    current = None       # the latest Progress of this process (what Ctrl-C reports)

    def __init__(self, unit: str, folders, trials: int, out: str, at_once: int = 1,
                 quiet: bool = False, clock=time.monotonic, say=None):
        self.unit, self.folders, self.trials, self.out = unit, list(folders), trials, out
        self.total, self.at_once = len(self.folders) * trials, at_once
        self.quiet, self.clock = quiet, clock
        self.say = say or (lambda line: print(line, flush=True))
        self.start = self.last_line = clock()
        self.before = self.done = self.count()    # finished in an earlier session
        self.finished_at = []                     # when each unit of this session was seen done
        self.finished = False
        Progress.current = self

    def count(self) -> int:
        """The units finished so far."""
        return finished_units(self.folders, self.trials)

    def time_left(self, now: float) -> str:
        """", about 4:10 left" if the units to run take as long as those finished: ``at_once``
        lanes, a unit starting on a lane when the one before it there finished; the
        units running now end one mean duration after they started (or, those running
        longer already, by more than a tenth, now: then the time left is a lower bound),
        the lane that frees first takes the next unit."""
        freed = sorted([self.start] * self.at_once + self.finished_at)  # a unit starts at each
        ends = sorted(self.finished_at)
        mean = sum(end - begin for begin, end in zip(freed, ends)) / len(ends)
        to_run = self.total - self.done
        running = [begin + mean for begin in freed[len(ends):][:to_run]]
        lanes = sorted(max(now, end) for end in running)
        for _ in range(to_run - len(lanes)):    # the units still waiting for a lane
            lanes[0] += mean
            lanes.sort()
        left = duration(max(lanes) - now)
        if now <= min(running) + POLL + 0.1 * mean:     # seen up to POLL late: not longer yet
            return f", about {left} left"
        longer = f"the running {self.unit} take longer than the {duration(mean)} of those finished"
        return f", {longer}" if left == "0:00" else f", more than {left} left ({longer})"

    def line(self) -> str:
        """"3 of 10 trials finished, 2:05 elapsed[, about 4:10 left]"."""
        now = self.clock()
        text = (f"{self.done} of {self.total} {self.unit} finished, "
                f"{duration(now - self.start)} elapsed")
        if self.before:
            text += f" ({self.before} finished before this session)"
        if self.finished_at and self.done < self.total:
            text += self.time_left(now)
        return text

    def update(self) -> None:
        """Print a line if a unit finished since the last one, or :data:`EVERY` s passed
        (until all have finished)."""
        done = self.count()
        self.finished_at += [self.clock()] * (done - self.done)
        if done != self.done or self.clock() - self.last_line >= EVERY:
            self.done, self.last_line = done, self.clock()
            if not self.quiet and done < self.total:     # the last: :meth:`finish`'s line
                self.say(f"progress: {self.line()}")

    def finish(self) -> None:
        """The run's last line: its units and its total time."""
        self.done, self.finished = self.count(), True
        if not self.quiet:
            self.say(f"finished: {self.done} of {self.total} {self.unit} in "
                     f"{duration(self.clock() - self.start)}")

    def interrupted(self) -> str:
        """What Ctrl-C leaves: the units kept and the command that continues the run."""
        self.done = self.count()
        checkpoints = len(glob.glob(os.path.join(self.out, "**", "*.checkpoint.npz"),
                                    recursive=True))
        kept = (f"{self.done} of {self.total} {self.unit} finished"
                + (f" and {checkpoints} checkpoint{'s' * (checkpoints > 1)} of unfinished "
                   f"ones" if checkpoints else "") + f", kept in {self.out}")
        if self.finished:
            kept = f"the run had finished ({self.done} {self.unit} in {self.out})"
        return (f"interrupted after {duration(self.clock() - self.start)}: {kept}; continue "
                f"with: {command(sys.argv[0], '--resume', self.out)}")


def wait_showing(futures, progress: Progress | None) -> None:
    """Wait until every future is done, updating ``progress`` meanwhile."""
    pending = set(futures)
    while pending:
        _, pending = concurrent.futures.wait(pending, timeout=POLL)
        if progress is not None:
            progress.update()


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def stop_cleanly(main, lost: str = "what it computed so far") -> None:
    """Run ``main()``; Ctrl-C or SIGTERM end the script with one line and exit code 130, no
    traceback: for a run with a :class:`Progress`, what it keeps and the command that
    continues it; otherwise that this script cannot continue, what is ``lost``, and the
    command that runs it again. (Worker processes stop with the run:
    :func:`mini_drlcma.study.runtime.stop_workers`.)"""
    before = signal.signal(signal.SIGTERM, _raise_interrupt)   # `kill` stops it as Ctrl-C does
    start = time.monotonic()
    try:
        main()
    except KeyboardInterrupt:
        progress = Progress.current
        if progress is not None:
            line = progress.interrupted()
        else:
            line = (f"interrupted after {duration(time.monotonic() - start)}: this script "
                    f"cannot continue a run, so {lost} cannot be kept; run it again with: "
                    f"{command(sys.argv[0], *sys.argv[1:])}")
        print(f"\n{line}", file=sys.stderr, flush=True)
        sys.exit(130)
    finally:
        signal.signal(signal.SIGTERM, before)


class WallClock:
    """``with WallClock(folder) as clock:``: the wall seconds of the run in ``folder``
    over all its sessions, kept in ``folder/wall_seconds.json`` (also when the block
    is interrupted); ``clock.seconds`` after the block."""

    def __init__(self, folder: str):
        self.path = os.path.join(folder, "wall_seconds.json")
        self.earlier = 0.0
        if os.path.exists(self.path):
            self.earlier = float(read_json(self.path, required=("wall_seconds",))["wall_seconds"])
        self.seconds = self.earlier

    def __enter__(self):
        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.seconds = self.earlier + time.perf_counter() - self.start
        write_text(self.path, json.dumps({"wall_seconds": self.seconds}))
        return False
