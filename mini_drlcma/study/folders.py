"""A run's output folder: what it holds, never writing over another run, and ``--resume``.

- :func:`refuse_other_run` (a tutorial's folder, marked by its ``run.json``) and
  :func:`prepare_out` (the main job's, with its ``config.json``): a folder that
  holds another run is refused, naming the command that continues that run.
- :func:`add_run_flags`, :func:`parse_run_args`: a tutorial's ``--resume DIR``
  continues the run in DIR with the flags it recorded (the main job's reads its
  ``config.json``: :func:`read_saved_run`).
- :func:`describe_run`, :func:`trial_status`, :func:`report_interrupt`: what a
  folder holds, where a trial stands, what Ctrl-C leaves of the main job's run.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import sys

from ..config import FinetuneConfig
from .cli import DamagedFile, Parser, command, read_json, write_text
from .experiment import trial_files
from .runtime import checkpoint_generation, config_from_json, config_to_json

RESULT_FILES = ("episodes.csv", "summary.json", "config.json")   # the main job's

# --- a tutorial's folder -------------------------------------------------------------

RUN_MARKER = "run.json"  # what a tutorial's run writes first into its output folder
HOW_IT_RUNS = ("--workers", "--quiet")   # the flags a resumed run may change: not its numbers


def add_run_flags(parser: Parser) -> None:
    """``--resume DIR`` and ``--quiet``, the flags of every tutorial that runs trials."""
    parser.add_argument("--resume", nargs="?", const=True, default=None, metavar="DIR",
                        help="continue the run in DIR with the flags it was started with "
                             "(its finished trials are kept; --workers and --quiet may "
                             "change); a bare --resume continues the run in --out")
    parser.add_argument("--quiet", action="store_true",
                        help="print the tables only: no progress lines")


def split_flags(argv) -> tuple:
    """(the run's own flags, its :data:`HOW_IT_RUNS` flags) in ``argv``, without
    ``--out`` and ``--resume`` and their values."""
    own, how, i = [], [], 0
    while i < len(argv):
        name, _, value = argv[i].partition("=")
        takes_value = not value and (name in ("--out", "--workers") or (
            name == "--resume" and i + 1 < len(argv) and not argv[i + 1].startswith("-")))
        part = argv[i:i + 1 + takes_value]
        if name in HOW_IT_RUNS:
            how += part
        elif name not in ("--out", "--resume"):
            own += part
        i += len(part)
    return own, how


def parse_run_args(parser: Parser, argv=None) -> argparse.Namespace:
    """The flags of a tutorial's run. ``--resume DIR`` continues the run in DIR with the
    flags its run.json recorded (a flag given again must have the same value; only
    :data:`HOW_IT_RUNS` may change). Afterwards ``args.resume`` is True or False,
    ``args.out`` the run's folder and ``args.flags`` the run's own flags."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    own, how = split_flags(argv)
    if isinstance(args.resume, str):
        folder = args.resume
        if "--out" in (a.partition("=")[0] for a in argv):
            parser.error(f"--resume {folder} continues the run in {folder}: drop --out")
        held = read_marker(parser, folder)
        if held is None and os.path.exists(os.path.join(folder, "config.json")):
            parser.error(f"--resume {folder} holds a run of the main job, not of this script: "
                         f"continue it with: python -m mini_drlcma --resume {folder}")
        if held is None:
            parser.error(f"--resume {folder}: no {RUN_MARKER} there, so no run of this "
                         f"script to continue; start one with: "
                         f"{command(sys.argv[0], *own, '--out', folder)}")
        script = held.get("script")
        if script and os.path.basename(script) != os.path.basename(sys.argv[0]):
            parser.error(f"--resume {folder} holds {describe_run(held, folder)}: continue it "
                         f"with: {command(script, '--resume', folder)}")
        if held.get("flags") is not None:
            refuse_other_flags(parser, folder, held, own)
            own = held["flags"]
        args = parser.parse_args([*own, *how, "--out", folder])
        args.resume = True
    args.resume, args.flags = bool(args.resume), own
    return args


def refuse_other_flags(parser: Parser, folder: str, held: dict, own) -> None:
    """``--resume`` with a flag the run was not started with, or with another value, is an
    error naming it."""
    names = lambda flags: [f.partition("=")[0] for f in flags if f.startswith("--")]  # noqa: E731
    dest = {option: a.dest for a in parser._actions for option in a.option_strings}
    given, saved = vars(parser.parse_args(own)), vars(parser.parse_args(held["flags"]))
    changed = [name for name in names(own) if name not in names(held["flags"])
               or given[dest[name]] != saved[dest[name]]]
    if changed:
        parser.error(f"--resume {folder} continues the run there with its own flags "
                     f"({' '.join(held['flags']) or 'none'}): drop {', '.join(changed)} "
                     f"(only {' and '.join(HOW_IT_RUNS)} may change)")


def read_marker(parser: Parser, out: str):
    """The run.json in ``out`` (None if there is none); a damaged one is a one-line error."""
    marker = os.path.join(out, RUN_MARKER)
    if not os.path.exists(marker):
        return None
    try:
        return read_json(marker, required=("kind", "fast"))
    except DamagedFile as err:
        parser.error(str(err))


def describe_run(held: dict, out: str) -> str:
    """What a folder holds by its run.json, e.g. "a --lab run of tutorial 09 (2 of 6
    branches finished)", "a run of tutorial 07 with --trials 10 (0 of 40 trials finished)"."""
    flags = held.get("flags")
    script = held.get("script")
    name = f"tutorial {os.path.basename(script)[:2]}" if script else held["kind"]
    mode = next((f for f in ("--fast", "--lab") if f in (flags or [])), None)
    mode = mode or ("--fast" if held["fast"] and flags is None else "")
    text = f"a {mode + ' ' if mode else ''}run of {name}"
    others = [f for f in flags or [] if f != mode]
    if others:
        text += f" with {' '.join(others)}"
    if "total" in held:
        done = sum(re.fullmatch(r"trial_\d+\.json", os.path.basename(path)) is not None
                   for path in glob.glob(os.path.join(out, "**", "trial_*.json"), recursive=True))
        text += f" ({done} of {held['total']} {held['unit']} finished)"
    return text


def refuse_other_run(parser: Parser, out: str, kind: str, fast: bool, resume: bool = False,
                     settings=None, flags=None, units=None):
    """Mark ``out`` as a run of ``kind`` (``fast`` or not) with ``settings`` (JSON data, e.g.
    the run's configs), its own ``flags`` (:func:`parse_run_args`) and ``units`` (total,
    e.g. "trials"), refusing a folder that holds a full run (or, for a full run, any
    run) unless the run continues it (``resume``) with the same settings. Each refusal
    names a command that works.

    A ``--fast`` run may write over an earlier ``--fast`` run of the same kind: its
    numbers compare with nothing."""
    settings = json.loads(json.dumps(settings))       # as the marker holds them
    flags = list(flags or [])
    elsewhere = f"choose another --out, e.g. {command(sys.argv[0], *flags, '--out', out + '_2')}"
    held = read_marker(parser, out)
    if held is not None:
        same = held["kind"] == kind and held["fast"] == fast
        holds = f"--out {out} holds {describe_run(held, out)}"
        if not same:
            script = held.get("script")
            parser.error(f"{holds}: {elsewhere}" + (f" (continue that run with: "
                         f"{command(script, '--resume', out)})" if script else ""))
        if not (fast or resume):
            again = ("--resume", out) if held.get("flags") is not None else \
                (*flags, "--resume", out)        # a run.json from before the flags: give them
            parser.error(f"{holds}: continue it with: {command(sys.argv[0], *again)}, or "
                         f"{elsewhere}")
        changed = resume and first_difference(held.get("settings", settings), settings)
        if changed:
            parser.error(f"--resume: --out {out} holds a run with other settings ({changed}): "
                         f"{elsewhere}")
    elif os.path.isdir(out) and os.listdir(out) and not resume:
        parser.error(f"--out {out} is not empty: {elsewhere}")
    os.makedirs(out, exist_ok=True)
    record = {"kind": kind, "fast": fast, "settings": settings, "script": sys.argv[0],
              "flags": flags}
    if units is not None:
        record.update(total=units[0], unit=units[1])
    write_text(os.path.join(out, RUN_MARKER), json.dumps(record))


def first_difference(held, new, where: str = "") -> str:
    """Where two JSON values first differ, "key.key: held, now new" ("" if they do not)."""
    if isinstance(held, dict) and isinstance(new, dict):
        for key in sorted(set(held) | set(new)):
            if key not in held or key not in new:
                return f"{where}{key}: in one run only"
            found = first_difference(held[key], new[key], f"{where}{key}.")
            if found:
                return found
        return ""
    return "" if held == new else f"{where.rstrip('.')}: {held!r}, now {new!r}"


# --- the main job's folder -------------------------------------------------------------

def prepare_out(out: str, cfg: FinetuneConfig, resume: bool) -> None:
    """Create ``out``; refuse a file, or a folder that holds another run's files."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise ValueError(f"--out {out} is a file, not a folder: choose another --out")
    config_path = os.path.join(out, "config.json")
    if os.path.exists(config_path):
        saved = read_json(config_path, required=("config",))
        if not resume or saved["config"] != json.loads(config_to_json(cfg)):
            raise ValueError(f"{out} holds {described(out, saved)}: continue it with: "
                             f"python -m mini_drlcma --resume {out}, or choose another --out")
    elif os.path.exists(os.path.join(out, RUN_MARKER)):
        raise ValueError(another_scripts_run(out))
    elif os.path.isdir(out) and any(os.path.exists(os.path.join(out, f)) for f in RESULT_FILES):
        raise ValueError(f"{out} holds another run's files; choose another --out")
    try:
        os.makedirs(out, exist_ok=True)
        probe = os.path.join(out, ".write_test")
        open(probe, "w").close()
        os.remove(probe)
    except OSError as err:
        raise ValueError(f"--out {out}: cannot write there ({err.strerror})") from None


def described(out: str, saved: dict) -> str:
    """What a main job's folder holds, e.g. "a run of the main job (1 of 2 trials finished)"."""
    trials = saved.get("trials")
    if not isinstance(trials, int):
        return "a run of the main job"
    done = sum(os.path.exists(trial_files(out, t)["result"]) for t in range(trials))
    return f"a run of the main job ({done} of {trials} trials finished)"


def another_scripts_run(out: str) -> str:
    """The refusal of a folder that holds a tutorial's run, naming the command that continues it."""
    held = read_json(os.path.join(out, RUN_MARKER), required=("kind", "fast"))
    again = f": continue it with: {command(held['script'], '--resume', out)}" \
        if "script" in held else ""
    return f"{out} holds {describe_run(held, out)}, not a run of the main job{again}"


def trial_status(out: str, trial: int) -> str:
    """Where trial ``trial`` of the run in ``out`` stands: finished, resumable from a
    checkpoint's generation, or to start again from the beginning."""
    files = trial_files(out, trial)
    if os.path.exists(files["result"]):
        return f"trial {trial}: finished"
    if os.path.exists(files["checkpoint"]):
        return (f"trial {trial}: resumes from its checkpoint at CMA-ES generation "
                f"{checkpoint_generation(files['checkpoint'])} (later generations run again)")
    return f"trial {trial}: starts from the beginning (its checkpoint is first written at the switch)"


def read_saved_run(folder: str) -> tuple:
    """(config, its config.json's record) of the run stored in ``folder``, for --resume."""
    path = os.path.join(folder, "config.json")
    saved = read_json(path, required=("config", "trials", "seed"))
    try:
        cfg = config_from_json(json.dumps(saved["config"]))
    except (KeyError, TypeError, ValueError) as err:
        raise DamagedFile(f"{path}: not a configuration of this package ({err!r})") from None
    if not (isinstance(saved["trials"], int) and saved["trials"] >= 1
            and isinstance(saved["seed"], int) and saved["seed"] >= 0):
        raise DamagedFile(f"{path}: trials must be an integer >= 1 and seed >= 0")
    return cfg, saved


def report_interrupt(out: str, trials: int, elapsed: float) -> None:
    """After Ctrl-C: where each trial stands, and the command that continues the run."""
    lines = [f"\ninterrupted after {elapsed:.0f} s:"]
    lines += [f"  {trial_status(out, t)}" for t in range(trials)]
    lines.append(f"continue with:  python -m mini_drlcma --resume {out}")
    print("\n".join(lines), file=sys.stderr)


