"""Grade exercises: each one in its own subprocess, a table of PASS/FAIL, exit code = failures.

Usage::

    python tutorials/exercises/grade.py                  # the shipped exercises
    python tutorials/exercises/grade.py students/*/      # every student's folder of ex*.py
    python tutorials/exercises/grade.py my_ex03.py --timeout 30

A PATH is an exercise file or a folder whose ``ex*.py`` files are graded.
A file named like a shipped exercise (``ex03_td_target.py``) is graded with
the SHIPPED ``check()`` called on the functions the student's file defines,
so an edited check or a copied ``checking.py`` changes nothing; any other
file is run as it is. The shipped folder (``checking.py``) and the project
root (``mini_drlcma``) come first on the subprocess's ``sys.path``, so copies
placed anywhere import them.

Any exception — in the student's code, at import, a syntax error — and a
run longer than ``--timeout`` seconds is a FAIL with a one-line cause. The
exit code is the number of FAILs, capped at 125 (shells reserve 126 and up).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mini_drlcma.study.cli import Parser

HERE = Path(__file__).resolve().parent          # tutorials/exercises: checking.py, ex*.py
ROOT = HERE.parent.parent                       # the project: mini_drlcma/
MAX_EXIT = 125


def exercise_files(paths: list) -> list:
    """The files to grade: each PATH itself, or a folder's ``ex*.py`` in name order.
    A PATH that does not exist is kept (it grades as FAIL)."""
    if not paths:
        paths = [HERE]
    files = []
    for path in map(Path, paths):
        files.extend(sorted(path.glob("ex*.py")) if path.is_dir() else [path])
    return files


def load_module(name: str, path: Path):
    """Import the file ``path`` as a module called ``name``."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def check_one(path: Path) -> bool:
    """Run one exercise's check in this process (the subprocess's side); True on PASS."""
    sys.path[:0] = [str(HERE), str(ROOT), str(path.resolve().parent)]   # shipped checking first
    from checking import one_line_cause
    try:
        student = load_module(f"student_{path.stem}", path)
        shipped_file = HERE / path.name
        if not shipped_file.exists() or shipped_file == path.resolve():
            return bool(student.check())
        shipped = load_module(f"shipped_{path.stem}", shipped_file)
        wanted = [f.__name__ for f in shipped.check.__defaults__]
        missing = [name for name in wanted if not callable(getattr(student, name, None))]
        if missing:
            print(f"FAIL {path.stem}: the file defines no function {', '.join(missing)}")
            return False
        return bool(shipped.check(*[getattr(student, name) for name in wanted]))
    except BaseException as err:  # noqa: BLE001  import errors, SystemExit, anything
        if isinstance(err, KeyboardInterrupt):
            raise
        print(f"FAIL {path.stem}: {one_line_cause(err)}")
        return False


def grade(path: Path, timeout: float) -> tuple:
    """(passed, detail) for one file, checked in a subprocess."""
    if not path.is_file():
        return False, "no such file"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(HERE), str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    try:
        done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--check-one",
                               str(path.resolve())], cwd=path.resolve().parent, env=env,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, f"timed out after {timeout:g} s"
    lines = done.stdout.splitlines()
    passed = done.returncode == 0 and any(line.startswith("PASS") for line in lines)
    first = next((line[5:] for line in lines if line.startswith(("PASS ", "FAIL "))), None)
    if first is None:   # the interpreter itself failed: the last line of its traceback
        errors = [line for line in done.stderr.splitlines() if line.strip()]
        first = errors[-1] if errors else f"exit code {done.returncode}, no output"
    return passed, first


def label(path: Path) -> str:
    """The path as the table shows it: relative to the working folder when inside it."""
    try:
        return str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def print_table(rows: list) -> None:
    width = max([len("exercise")] + [len(name) for name, _, _ in rows])
    print(f"{'exercise':<{width}}  result  the check's first line")
    for name, passed, detail in rows:
        print(f"{name:<{width}}  {'PASS' if passed else 'FAIL':<6}  {shortened(detail, 110)}")


def shortened(text: str, limit: int) -> str:
    """``text`` cut at the last space before ``limit`` characters, "…" marking the cut."""
    return text if len(text) <= limit else text[:text.rfind(" ", 0, limit)] + " …"


def positive_seconds(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def at_least_one(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def main(argv=None) -> int:
    parser = Parser(description=__doc__.split("\n\n")[0])   # one-line errors, no abbreviations
    parser.add_argument("paths", nargs="*", metavar="PATH",
                        help="exercise files or folders of ex*.py (default: the shipped ones)")
    parser.add_argument("--timeout", type=positive_seconds, default=60.0,
                        help="seconds one exercise may run (default 60)")
    parser.add_argument("--jobs", type=at_least_one, default=1,
                        help="exercises checked at the same time (default 1)")
    parser.add_argument("--check-one", metavar="FILE", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.check_one:
        return 0 if check_one(Path(args.check_one)) else 1
    start = time.perf_counter()
    files = exercise_files(args.paths)
    with ThreadPoolExecutor(args.jobs) as pool:   # threads that wait on subprocesses
        results = list(pool.map(lambda path: grade(path, args.timeout), files))
    rows = [(label(path), passed, detail) for path, (passed, detail) in zip(files, results)]
    if not rows:
        print("no exercise files (ex*.py) found in " + " ".join(args.paths))
        return 1
    print_table(rows)
    failures = sum(not passed for _, passed, _ in rows)
    print(f"{len(rows) - failures} of {len(rows)} passed, {failures} failed "
          f"({time.perf_counter() - start:.1f} s)")
    return min(failures, MAX_EXIT)


if __name__ == "__main__":
    sys.exit(main())
