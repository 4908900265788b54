"""The lecturer's solutions of tutorials/exercises/, written out in plain NumPy.

One module per exercise, named like it. Each holds the solved functions, the
tuple ``SOLUTION`` (the arguments that make the exercise's ``check()`` PASS,
in the order of its parameters) and ``WRONG``: plausible wrong answers a
student hands in, ``{what is wrong: tuple of functions}``, each of which
the check must FAIL; and ``RIGHT``, ``{the style: tuple of functions}``:
correct answers written otherwise (a loop, einsum, another equivalent
formula), each of which the check and the hidden cases must PASS
(tests/test_exercises.py proves all three). The hidden cases are in
``hidden/``; :func:`hidden` loads one.
"""

import importlib.util
import sys
from pathlib import Path

HIDDEN = Path(__file__).parent / "hidden"
EXERCISES = Path(__file__).parents[2] / "tutorials" / "exercises"


def hidden(name):
    """The lecturer's hidden cases of exercise ``name`` (they import the shipped checks)."""
    spec = importlib.util.spec_from_file_location(f"hidden_{name}", HIDDEN / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(EXERCISES))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(EXERCISES))
    return module
