"""ex10–ex18: every correct answer of another style in a solution file's RIGHT catalogue
PASSes the visible check and the hidden cases; the FAIL messages of the checks name the
mistake where a check can tell (ex10's inputs changed in place, ex14's term of C, ex15's and
ex18's dtypes, ex17's pairing, resampling or percentile)."""

import importlib
import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXERCISES = ROOT / "tutorials" / "exercises"
HIDDEN = ROOT / "tests" / "exercise_solutions" / "hidden"
NAMES = sorted(p.stem for p in EXERCISES.glob("ex1[0-8]_*.py"))


def load(name):
    sys.path.insert(0, str(EXERCISES))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(EXERCISES))


def hidden(name):
    spec = importlib.util.spec_from_file_location(f"hidden_{name}", HIDDEN / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(EXERCISES))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(EXERCISES))
    return module


def solution(name):
    return importlib.import_module(f"exercise_solutions.{name}")


def cause(name, functions, check=None):
    """The FAIL cause of the visible check ("" on PASS)."""
    check = check or load(f"checks.{name}")
    return load("checking").outcome(lambda: check.compare(*functions))[1]


RIGHT = [(name, what) for name in NAMES for what in getattr(solution(name), "RIGHT", {})]


def test_ex10_to_ex18_hold_two_right_and_seven_wrong_answers():
    assert len(NAMES) == 9
    for name in NAMES:
        assert len(getattr(solution(name), "RIGHT", {})) >= 2 and len(solution(name).WRONG) >= 7, name


@pytest.mark.parametrize("name, what", RIGHT, ids=[f"{n[:4]}: {w}" for n, w in RIGHT])
def test_a_right_answer_passes_the_check_and_the_hidden_cases(name, what):
    functions = solution(name).RIGHT[what]
    assert cause(name, functions) == ""
    assert cause(name, functions, hidden(name)) == ""


def test_ex14_names_the_term_of_c_that_differs():
    name = "ex14_cmaes_covariance"
    answers = solution(name)
    for what, term in answers.TERM_OF.items():
        first = cause(name, answers.WRONG[what]).split("\n", 1)[0]
        assert f": the {term} " in first and "differs from the reference" in first, (what, first)


def test_ex17_names_the_step_that_is_off():
    name = "ex17_paired_bootstrap_ci"
    answers = solution(name)
    for what, kind in answers.KIND_OF.items():
        first = cause(name, answers.WRONG[what]).split("\n", 1)[0]
        assert f": {kind} is off, the bounds are those of" in first, (what, first)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_every_right_answer_passes_through_the_grader_with_the_hidden_cases(name, tmp_path):
    from test_grader import read_csv, run_grader
    functions = ", ".join(load(f"checks.{name}").FUNCTIONS)
    folders = []
    for i, what in enumerate(solution(name).RIGHT):
        folder = tmp_path / f"right{i}"
        folder.mkdir()
        (folder / "answers.py").write_text(
            (ROOT / "tests" / "exercise_solutions" / f"{name}.py").read_text())
        (folder / f"{name}.py").write_text(f"from answers import RIGHT\n\n"
                                           f"{functions}, = RIGHT[{what!r}]\n")
        folders.append(folder.name)
    done = run_grader(*folders, "--hidden", HIDDEN, "--timeout", "120", "--csv", "out.csv",
                      cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    rows = [row for row in read_csv(tmp_path / "out.csv") if row["exercise"] == name]
    assert len(rows) == len(folders) and all(row["result"] == "PASS" for row in rows), rows
