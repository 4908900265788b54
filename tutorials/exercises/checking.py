"""The self-check shared by the exercises: compare a student's function with a reference
written in the exercise (a formula, a loop, or central finite differences)."""

import os
import traceback

import numpy as np


def run_check(name: str, compare) -> bool:
    """Run ``compare()`` (which raises AssertionError on a mismatch); print PASS or FAIL.

    A stub that still raises NotImplementedError counts as FAIL, and so does *any*
    other exception raised by the student's code (KeyError, AttributeError,
    ZeroDivisionError, ...): it is reported as one FAIL line naming the exception,
    its message and the line that raised it, never as a traceback.
    """
    try:
        compare()
    except NotImplementedError:
        print(f"FAIL {name}: not implemented yet (fill in the blank)")
        return False
    except AssertionError as err:
        print(f"FAIL {name}: AssertionError: {shorten(str(err).strip())}")
        return False
    except Exception as err:  # noqa: BLE001  a student's bug of any kind is a FAIL
        print(f"FAIL {name}: {one_line_cause(err)}")
        return False
    print(f"PASS {name}")
    return True


def one_line_cause(err: BaseException) -> str:
    """``err`` as one line: its type, the first line of its message, and where it was
    raised (file name and line number of the innermost frame)."""
    message = str(err).strip().split("\n", 1)[0]
    frames = traceback.extract_tb(err.__traceback__)
    where = f" (at {os.path.basename(frames[-1].filename)} line {frames[-1].lineno})" if frames else ""
    return f"{type(err).__name__}: {message}{where}" if message else f"{type(err).__name__}{where}"


def shorten(message: str, limit: int = 300) -> str:
    """``message`` cut at the last line end before ``limit`` characters (never inside a
    line, so never inside a number); a first line longer than that is kept whole."""
    if len(message) <= limit:
        return message
    cut = message.rfind("\n", 0, limit)
    kept = message[:cut] if cut > 0 else message.split("\n", 1)[0]
    return kept + "\n  [...]" if len(kept) < len(message) else kept


def assert_close(mine, expected, what):
    """Agreement with a reference written out in the exercise (float64: rtol 1e-9)."""
    assert_allclose(mine, expected, 1e-9, 1e-12, what)


def assert_allclose(mine, expected, rtol, atol, what):
    """np.testing.assert_allclose, its message starting with ``what`` (so that a FAIL
    line names the quantity that differs)."""
    try:
        np.testing.assert_allclose(mine, expected, rtol=rtol, atol=atol)
    except AssertionError as err:
        details = str(err).strip().split("\n", 1)[-1]   # after "Not equal to tolerance ..."
        raise AssertionError(f"{what} differs from the reference (rtol {rtol:g}, atol {atol:g})"
                             f"\n{details}") from None


def numeric_gradient(loss, array, eps=1e-6):
    """Central finite differences of the scalar ``loss()`` w.r.t. ``array`` (changed in
    place and restored)."""
    grad = np.zeros_like(array)
    for i in np.ndindex(array.shape):
        keep = array[i]
        array[i] = keep + eps
        up = loss()
        array[i] = keep - eps
        down = loss()
        array[i] = keep
        grad[i] = (up - down) / (2 * eps)
    return grad


def assert_close_fd(mine, numeric, what):
    """Agreement with a finite-difference gradient (float64, step 1e-6)."""
    assert_allclose(mine, numeric, 1e-5, 1e-7, what)
