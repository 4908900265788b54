"""Exercise 9 — the head θ_a as one flat vector, and back.

CMA-ES searches over one vector; the network wants a dict of arrays. Task:
``flatten_head(params)`` concatenates every array of the dict, in key
order, into one 1-D vector; ``unflatten_head(vec, like)`` cuts a vector back
into a new dict with the keys and shapes of ``like``.

Run ``python ex09_flatten_head.py`` to check against the layout written out in
``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np

from checking import assert_close, run_check


def flatten_head(params):
    # ---- your code here ----
    raise NotImplementedError


def unflatten_head(vec, like):
    # ---- your code here ----
    raise NotImplementedError


def check(flatten=flatten_head, unflatten=unflatten_head) -> bool:
    def compare():
        rng = np.random.default_rng(9)
        for shapes in ({"W0": (2, 3), "b0": (3,), "gain0": (3,), "W1": (3, 4), "b1": (4,)},
                       {"W0": (3, 5), "b0": (5,)}):
            params = {k: rng.standard_normal(shape) for k, shape in shapes.items()}
            expected = []
            for k in shapes:  # key order, each array row by row
                expected.extend(params[k].ravel().tolist())
            assert_close(flatten(params), np.array(expected), "flat vector")
            vec = rng.standard_normal(len(expected))
            mine, start = unflatten(vec, params), 0
            assert list(mine) == list(shapes), "same keys, same order"
            for k, shape in shapes.items():
                size = int(np.prod(shape))
                assert_close(mine[k], vec[start:start + size].reshape(shape), k)
                start += size
    return run_check("flatten and unflatten the head", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
