"""The FAIL messages of ex14 and ex17 name the mistake: ex14 the term of C that differs
(the decay, the rank-one or the rank-μ part), ex17 the step that is off (the pairing, the
sign, the resampling or the percentile). The RIGHT and WRONG catalogues of every exercise
are tested in test_exercises.py and, through the grader, in test_grader.py."""

import importlib
import importlib.util
import sys
from pathlib import Path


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
