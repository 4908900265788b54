"""The command-line layer shared by ``python -m mini_drlcma`` and every tutorial, and the
checks of every file a run reads back.

- :class:`Parser`: argparse with the package's rules. A bad value is one line,
  ``error: argument --trials: must be at least 1, got 0``, and exit code 2,
  before anything is written; abbreviations of a flag are not accepted
  (``--episode`` is not ``--episodes``).
- :func:`at_least`, :func:`positive`, :func:`weights`, :func:`out_folder`, :func:`env_id`: the
  ``type=`` of the flags, each checking its value as it is parsed.
- :func:`command`, :func:`write_text`: a shell command to print, a file written atomically.
- :func:`read_json`, :func:`read_csv`: a damaged or foreign file is a
  :class:`DamagedFile` error naming the file and what is wrong.
"""

from __future__ import annotations

import argparse
import csv
import difflib
import json
import math
import os
import shlex
import sys


class Parser(argparse.ArgumentParser):
    """An ``argparse.ArgumentParser`` without abbreviations whose errors are one line."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        flag, _, why = message.partition(": ")
        if message.startswith("argument ") and why:   # "--trials must be at least 1, got 0"
            message = f"{flag[len('argument '):]} {why}"
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def at_least(low: int):
    """The ``type=`` of an integer flag whose values must be ``low`` or more."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {value}")
        return value
    parse.__name__ = f"integer >= {low}"
    return parse


def positive(text: str) -> float:
    """The ``type=`` of a flag that takes a finite number above 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def weights(names, kind: str = "name"):
    """The ``type=`` of a flag ``name=w,name=w,...``: {name: w}, each name one of ``names``
    (a ``kind``, for the error) and each w a finite number."""
    def parse(text: str) -> dict:
        found = {}
        for item in text.split(","):
            name, sep, value = item.partition("=")
            if not sep:
                raise argparse.ArgumentTypeError(f"expected name=weight,..., got {item!r}")
            if name not in names:
                raise argparse.ArgumentTypeError(f"unknown {kind} {name!r} (known: "
                                                 f"{', '.join(names)})")
            if name in found:
                raise argparse.ArgumentTypeError(f"{name} given twice")
            try:
                found[name] = float(value)
            except ValueError:
                raise argparse.ArgumentTypeError(f"{name}: not a number, {value!r}") from None
            if not math.isfinite(found[name]):
                raise argparse.ArgumentTypeError(f"{name}: must be finite, got {value}")
        return found
    parse.__name__ = "name=weight list"
    return parse


def out_folder(text: str) -> str:
    """The ``type=`` of an output folder: a folder, or a path where one can be made."""
    if os.path.exists(text) and not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text} is a file, not a folder")
    parent = os.path.dirname(os.path.abspath(text))
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text}: cannot write there ({parent} is not a "
                                         f"writable folder)")
    return text


def env_id(text: str) -> str:
    """The ``type=`` of a gymnasium id: registered (MinAtar's only with its extra)."""
    import gymnasium as gym
    import mini_drlcma

    if text.startswith("MinAtar/") and not mini_drlcma.MINATAR_INSTALLED:
        raise argparse.ArgumentTypeError(
            f"{text} needs MinAtar, an optional extra: pip install 'mini_drlcma[minatar]' "
            f"(from a clone: pip install '.[minatar]')")
    try:
        gym.spec(text)
    except Exception:
        ids = list(gym.envs.registry)
        close = [i for i in ids if i.split("/")[-1] == text.split("/")[-1]]
        close += [i for i in difflib.get_close_matches(text, ids, n=3) if i not in close]
        hint = f"; did you mean {' or '.join(repr(i) for i in close)}?" if close else ""
        raise argparse.ArgumentTypeError(f"unknown environment id {text!r}"
                                         f"{hint}") from None
    return text


def command(script: str, *args: str) -> str:
    """The shell command that runs ``script`` with ``args``."""
    return shlex.join(["python", script, *args])


def write_text(path: str, text: str) -> None:
    """``text`` to ``path``, atomically (a temporary file beside it, then ``os.replace``)."""
    with open(f"{path}.tmp", "w") as f:
        f.write(text)
    os.replace(f"{path}.tmp", path)


# --- files read back ----------------------------------------------------------------

class DamagedFile(ValueError):
    """A file a run reads back is missing, damaged or not what it should be."""


def read_json(path: str, required=()) -> dict:
    """The JSON object in ``path``, with at least the keys ``required``."""
    try:
        with open(path) as f:
            data = json.load(f)
    except FileNotFoundError:
        raise DamagedFile(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise DamagedFile(f"{path}: not a readable JSON file ({err})") from None
    if not isinstance(data, dict):
        raise DamagedFile(f"{path}: expected a JSON object, found {type(data).__name__}")
    missing = [k for k in required if k not in data]
    if missing:
        raise DamagedFile(f"{path}: missing {', '.join(missing)} (not a file of this run?)")
    return data


def read_csv(path: str, columns, types=None) -> list:
    """The rows of the CSV file ``path`` (dicts), which must have ``columns`` and a row;
    ``types`` ({column: int or float}) turns those columns' text into numbers."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError:
        raise DamagedFile(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise DamagedFile(f"{path}: not a readable CSV file ({err})") from None
    if not rows:
        raise DamagedFile(f"{path}: no rows")
    missing = [c for c in columns if c not in rows[0]]
    if missing:
        raise DamagedFile(f"{path}: missing the column(s) {', '.join(missing)}")
    if any(None in row.values() or None in row for row in rows):
        raise DamagedFile(f"{path}: a row has too few or too many fields (truncated?)")
    try:
        for row in rows:
            for key, kind in (types or {}).items():
                row[key] = kind(row[key])
    except ValueError as err:
        raise DamagedFile(f"{path}: {err}") from None
    return rows


# --- the numbers a tutorial documents -------------------------------------------------

def compare_with_documented(what: str, value: float, documented: float, digits: int = 4) -> bool:
    """Print whether ``value`` is the documented number (to ``digits`` decimals), and where
    to read why it may differ; returns whether it is."""
    same = round(value, digits) == round(documented, digits)
    if same:
        print(f"{what}: {value:.{digits}f}, as documented")
    else:
        import mini_drlcma
        pinned = "" if mini_drlcma.KERNELS_PINNED else " (the CPU kernels were not pinned)"
        print(f"{what}: {value:.{digits}f}, the documentation has {documented:.{digits}f}"
              f"{pinned}: docs/reproducibility.md says why a machine's digits can differ")
    return same
