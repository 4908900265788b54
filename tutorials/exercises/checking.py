"""The self-check shared by the exercises: compare a student's function with the package's."""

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
        print(f"FAIL {name}: {type(err).__name__}: {str(err).strip()[:300]}")
        return False
    print(f"PASS {name}")
    return True


def assert_close(mine, expected, what):
    np.testing.assert_allclose(mine, expected, rtol=1e-9, atol=1e-12, err_msg=what)
