"""The self-check shared by the exercises: compare a student's function with a reference
written in the exercise (a formula, a loop, or central finite differences)."""

import numpy as np


def run_check(name: str, compare) -> bool:
    """Run ``compare()`` (which raises AssertionError on a mismatch); print PASS or FAIL.

    A stub that still raises NotImplementedError counts as FAIL.
    """
    try:
        compare()
    except NotImplementedError:
        print(f"FAIL {name}: not implemented yet (fill in the blank)")
        return False
    except (AssertionError, ValueError, TypeError, IndexError) as err:
        print(f"FAIL {name}: {type(err).__name__}: {shorten(str(err).strip())}")
        return False
    print(f"PASS {name}")
    return True


def shorten(message: str, limit: int = 300) -> str:
    """``message`` cut at the last line end before ``limit`` characters (never inside a
    line, so never inside a number); a first line longer than that is kept whole."""
    if len(message) <= limit:
        return message
    cut = message.rfind("\n", 0, limit)
    kept = message[:cut] if cut > 0 else message.split("\n", 1)[0]
    return kept + "\n  [...]" if len(kept) < len(message) else kept


def assert_close(mine, expected, what):
    np.testing.assert_allclose(mine, expected, rtol=1e-9, atol=1e-12, err_msg=what)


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
    np.testing.assert_allclose(mine, numeric, rtol=1e-5, atol=1e-7, err_msg=what)
