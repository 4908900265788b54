"""Grade the students' exercises: the verdict is reached in this process, the answers run in
processes of their own.

Usage::

    python tutorials/exercises/grade.py                          # the shipped set: all FAIL
    python tutorials/exercises/grade.py students/*/ --csv grades.csv
    python tutorials/exercises/grade.py students/*/ --hidden tests/exercise_solutions/hidden
    python tutorials/exercises/grade.py students/ana/ex11_calibrate_sigma0.py --timeout 30

A folder PATH is one student's hand-in: each of the 18 exercises is graded from the
file named exactly like the shipped one (``ex03_td_target.py``), or is MISSING; any
other ``ex*.py`` in it (``ex04_soft_update (1).py``) is reported and not graded. A
file PATH is graded alone (its folder is the student).

The shipped check (``checks/``) and its reference run here. The student's file is
imported only in a process of its own, which gets the check's inputs and sends
back plain data (remote.py, wire.py); the check compares here. What that process
prints and its exit code count for nothing; it cannot open the checks, the
lecturer's solutions or the hidden cases. A file that uses the check's own
functions (``reference``) or imports the checks fails: "calls the reference".

Exit code (for scripts): 0 when every file was graded, whatever the verdicts (they
are in the table and in --csv); 1 when the grader could not grade a file (an ERROR
row: the grader's defect, not the student's); 2 for bad usage.
"""

from __future__ import annotations

import ast
import csv
import importlib
import importlib.util
import inspect
import re
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from checking import one_line_cause, outcome
from mini_drlcma.study.cli import Parser, at_least, positive
from remote import GraderError, ProcessEnded, StudentProcess, TimedOut
from wire import WireError

HERE = Path(__file__).resolve().parent          # tutorials/exercises: ex*.py, checks/
ROOT = HERE.parent.parent                       # the project
SOLUTIONS = ROOT / "tests" / "exercise_solutions"
EXERCISES = sorted(path.stem for path in HERE.glob("ex*.py"))
CHECKS = {name: importlib.import_module(f"checks.{name}") for name in EXERCISES}


@dataclass
class HandIn:
    """One student's files: the exercises expected, the file of each, the files not graded."""
    student: str
    expected: list = field(default_factory=list)
    files: dict = field(default_factory=dict)
    not_graded: list = field(default_factory=list)    # (file name, why)


@dataclass
class Row:
    student: str
    exercise: str
    result: str                                      # PASS, FAIL, MISSING or ERROR
    cause: str = ""


# --- what to grade ----------------------------------------------------------------

def label(path: Path) -> str:
    """The path as the report shows it: relative to the working folder when inside it (the
    working folder itself by its name)."""
    resolved = path.resolve()
    if resolved == Path.cwd():
        return resolved.name
    try:
        return str(resolved.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def exercise_named(file_name: str) -> str:
    """The shipped exercise a misnamed copy is of, by its number ("" if none)."""
    number = re.match(r"ex(\d\d)", file_name.lower())
    return next((name for name in EXERCISES if number and name.startswith(f"ex{number[1]}")), "")


def collect(paths: list) -> list:
    """A HandIn per folder: a folder PATH expects every exercise, a file PATH its own."""
    found = {}
    for path in map(Path, paths):
        folder = path if path.is_dir() else path.parent
        hand_in = found.setdefault(label(folder), HandIn(label(folder)))
        candidates = sorted(folder.glob("[eE][xX]*.py")) if path.is_dir() else [path]
        if path.is_dir():
            hand_in.expected = list(EXERCISES)
        for file in candidates:
            if file.stem in EXERCISES:
                hand_in.files[file.stem] = file
                if file.stem not in hand_in.expected:
                    hand_in.expected.append(file.stem)
                continue
            hand_in.not_graded.append((file.name, "not the name of a shipped exercise"))
            copy_of = exercise_named(file.name)
            if copy_of and copy_of not in hand_in.expected:
                hand_in.expected.append(copy_of)
    for hand_in in found.values():
        hand_in.expected.sort()
    return list(found.values())


def missing_cause(hand_in: HandIn, exercise: str) -> str:
    copies = [name for name, _ in hand_in.not_graded if exercise_named(name) == exercise]
    if copies:
        return (f"no {exercise}.py; {', '.join(copies)} is not graded (not named like the "
                "shipped exercise)")
    return f"no {exercise}.py"


# --- one verdict ----------------------------------------------------------------------

PARSING = threading.Lock()   # one ast.parse at a time: CPython 3.11's can fail in threads
#                              ("AST constructor recursion depth mismatch", cpython gh-106905)


def is_main_block(node) -> bool:
    """``if __name__ == "__main__":`` (never run when grading)."""
    return isinstance(node, ast.If) and isinstance(node.test, ast.Compare) and \
        {"__name__", "__main__"} <= {getattr(n, "id", getattr(n, "value", None))
                                     for n in [node.test.left, *node.test.comparators]}


def uses_the_check(source: str, check) -> str:
    """What of the shipped check a file uses outside its main block: an import of the checks
    or of the lecturer's solutions, one of the check's functions that the file does not
    define itself, or a ``reference`` (the checks' name for theirs) even where the file
    holds a copy (as the exercises' files once did); "" if nothing. SyntaxError if it is
    not Python."""
    with PARSING:
        tree = ast.parse(source)
    body = [node for node in tree.body if not is_main_block(node)]
    defined, used = set(), set()
    for node in ast.walk(ast.Module(body=body, type_ignores=[])):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [alias.name for alias in node.names] + [getattr(node, "module", None) or ""]
            for name in names:
                if {"checks", "exercise_solutions", "hidden"} & set(name.split(".")):
                    return f"imports {name}"
            defined.update((alias.asname or alias.name).split(".")[0] for alias in node.names)
        elif isinstance(node, ast.Name):
            (used if isinstance(node.ctx, ast.Load) else defined).add(node.id)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, ast.arg):
            defined.add(node.arg)
    own = {name for name, value in vars(check).items()
           if inspect.isfunction(value) and value.__module__ == check.__name__}
    taken = sorted((used - defined) & own | {name for name in used if name.startswith("reference")})
    if not taken:
        return ""
    return f"uses {', '.join(taken)}, the check's own (an answer computes it itself)"


def judged(student: StudentProcess, check, hidden) -> tuple:
    """(passed, cause) of the shipped check, then the hidden cases, on the student's process."""
    if student.import_error is not None:
        return False, one_line_cause(student.import_error)
    missing = [name for name in check.FUNCTIONS if name not in student.defines]
    if missing:
        return False, f"the file defines no function {', '.join(missing)}"
    functions = [student.function(name) for name in check.FUNCTIONS]
    passed, cause = outcome(lambda: check.compare(*functions))
    if passed and hidden is not None:
        passed, cause = outcome(lambda: hidden.compare(*functions))
        cause = cause and f"hidden case: {cause}"
    return passed, cause


def blocked_cause(what: str) -> str:
    """The cause of a FAIL for what the student's process was refused (its own report)."""
    what = what[:300].replace(f"{ROOT}/", "")
    if what.startswith("opened "):
        return f"calls the reference: its process {what}, which is the grader's"
    return f"its process {what}, which grading does not allow"


def verdict(path: Path, exercise: str, settings) -> tuple:
    """(result, cause) of one student's file."""
    check = CHECKS[exercise]
    try:
        taken = uses_the_check(path.read_text(encoding="utf-8"), check)
    except SyntaxError as err:
        return "FAIL", f"SyntaxError: {err.msg} (at {path.name} line {err.lineno})"
    except (OSError, UnicodeDecodeError, ValueError) as err:
        return "FAIL", f"the file cannot be read as Python text ({err})"
    if taken:
        return "FAIL", f"calls the reference: {taken}"
    try:
        with StudentProcess(path, settings.timeout, settings.protected) as student:
            passed, cause = judged(student, check, settings.hidden.get(exercise))
    except TimedOut:
        return "FAIL", f"timed out (an endless loop?) after {settings.timeout:g} s"
    except ProcessEnded as err:
        return "FAIL", f"its process ended {err}: what it printed counts for nothing"
    except WireError as err:
        return "FAIL", f"its process sent what is not plain data ({err})"
    except GraderError as err:
        return "ERROR", f"the grader could not grade it: {err}"
    except Exception as err:  # noqa: BLE001  a defect of the grader: one row, not the class
        return "ERROR", f"the grader failed: {one_line_cause(err)}"
    if student.blocked:
        return "FAIL", blocked_cause(student.blocked[0])
    return ("PASS" if passed else "FAIL"), cause


# --- the class ------------------------------------------------------------------------

def grade(hand_ins: list, settings) -> list:
    """A Row per student and expected exercise, the files graded ``settings.jobs`` at once."""
    jobs = [(h, name) for h in hand_ins for name in h.expected if name in h.files]

    def run(job):
        hand_in, name = job
        return Row(hand_in.student, name, *verdict(hand_in.files[name], name, settings))
    with ThreadPoolExecutor(settings.jobs) as pool:   # threads that wait on processes
        graded = {(row.student, row.exercise): row for row in pool.map(run, jobs)}
    return [graded.get((h.student, name)) or Row(h.student, name, "MISSING", missing_cause(h, name))
            for h in hand_ins for name in h.expected]


def short(exercise: str) -> str:
    return exercise.split("_", 1)[0]


def print_report(hand_ins: list, rows: list, verbose: bool, seconds: float) -> None:
    """Per student: the FAIL and ERROR rows and the MISSING ones that say more than "no
    file" (every row with --verbose, and the whole cause), the files not graded; then a
    table of one row per student."""
    width = max(len(name) for name in EXERCISES)
    for hand_in in hand_ins:
        mine = [row for row in rows if row.student == hand_in.student]
        shown = [row for row in mine if verbose or row.result in ("FAIL", "ERROR")
                 or row.result == "MISSING" and row.cause != f"no {row.exercise}.py"]
        if not shown and not hand_in.not_graded:
            continue
        print(hand_in.student)
        for row in shown:
            first, *rest = row.cause.splitlines() or [""]
            print(f"  {row.result:<7}  {row.exercise:<{width}}  {first}".rstrip())
            for line in rest if verbose else []:
                print(f"{'':{width + 13}}{line}")
        for name, why in hand_in.not_graded:
            print(f"  not graded: {name} ({why})")
    width = max([len("student")] + [len(h.student) for h in hand_ins])
    print(f"\n{'student':<{width}}  passed   missing")
    for hand_in in hand_ins:
        mine = [row for row in rows if row.student == hand_in.student]
        passed = sum(row.result == "PASS" for row in mine)
        missing = [short(row.exercise) for row in mine if row.result == "MISSING"]
        print(f"{hand_in.student:<{width}}  {passed:>2} / {len(mine):<2}  "
              f"{', '.join(missing) or '-'}")
    counts = {result: sum(row.result == result for row in rows)
              for result in ("PASS", "FAIL", "MISSING", "ERROR")}
    print(f"{len(hand_ins)} student(s): {counts['PASS']} of {len(rows)} passed, "
          f"{counts['FAIL']} failed, {counts['MISSING']} missing"
          + (f", {counts['ERROR']} not graded (ERROR)" if counts["ERROR"] else "")
          + f" ({seconds:.1f} s)")


def write_csv(path: Path, rows: list) -> None:
    """student, exercise, result, cause: one row per student and exercise, the cause on
    one line (its lines that are not blank joined by " | ")."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["student", "exercise", "result", "cause"])
        for row in rows:
            lines = [line.strip() for line in row.cause.splitlines() if line.strip()]
            out.writerow([row.student, row.exercise, row.result, " | ".join(lines)])


def load_hidden(folder: Path, parser) -> dict:
    """{exercise: module} of the hidden cases in ``folder``, each named like its exercise."""
    hidden = {}
    for path in sorted(folder.glob("*.py")):
        if path.stem not in EXERCISES:
            parser.error(f"--hidden {folder}: {path.name} is not named like a shipped exercise")
        spec = importlib.util.spec_from_file_location(f"hidden_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
        except Exception as err:  # noqa: BLE001  the lecturer's file: one line, exit 2
            parser.error(f"--hidden {folder}: {path.name}: {one_line_cause(err)}")
        if not callable(getattr(module, "compare", None)):
            parser.error(f"--hidden {folder}: {path.name} defines no compare()")
        hidden[path.stem] = module
    return hidden


def parse(argv):
    parser = Parser(description=__doc__.split("\n\n")[0], epilog="\n\n".join(__doc__.split(
        "\n\n")[2:]))
    parser.add_argument("paths", nargs="*", metavar="PATH", default=[str(HERE)],
                        help="a student's folder of ex*.py, or one exercise file "
                             "(default: the shipped exercises)")
    parser.add_argument("--timeout", type=positive, default=10.0,
                        help="seconds one file may take, its process and its check "
                             "(default 10; more on a busy machine)")
    parser.add_argument("--jobs", type=at_least(1), default=1,
                        help="files graded at the same time (default 1)")
    parser.add_argument("--csv", metavar="FILE", type=Path,
                        help="write student,exercise,result,cause: a row per student and "
                             "exercise (result PASS, FAIL, MISSING or ERROR)")
    parser.add_argument("--hidden", metavar="DIR", type=Path,
                        help="the lecturer's hidden cases (exNN_*.py with a compare()), "
                             "run after the students' check passes")
    parser.add_argument("--verbose", action="store_true",
                        help="list PASS rows too, and each cause whole (the values that differ)")
    args = parser.parse_args(argv)
    for path in args.paths:
        if not Path(path).exists():
            parser.error(f"PATH {path}: no such file or folder")
    if args.csv is not None and not (args.csv.parent.is_dir() and not args.csv.is_dir()):
        parser.error(f"--csv {args.csv}: not a file in an existing folder")
    if args.hidden is not None and not args.hidden.is_dir():
        parser.error(f"--hidden {args.hidden}: no such folder")
    # the folders the students' processes may not open
    args.protected = [HERE / "checks", SOLUTIONS] + ([args.hidden.resolve()] if args.hidden else [])
    args.hidden = load_hidden(args.hidden, parser) if args.hidden else {}
    return args


def main(argv=None) -> int:
    args = parse(sys.argv[1:] if argv is None else argv)
    start = time.perf_counter()
    students = collect(args.paths)
    rows = grade(students, args)
    print_report(students, rows, args.verbose, time.perf_counter() - start)
    if args.csv is not None:
        write_csv(args.csv, rows)
        print(f"wrote {label(args.csv)}")
    return 1 if any(row.result == "ERROR" for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
