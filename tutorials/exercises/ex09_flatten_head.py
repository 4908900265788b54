"""Exercise 9 — the head θ_a as one flat vector, and back.

CMA-ES searches over one vector; the network wants a dict of arrays. Task:
``flatten_head(params)`` concatenates every array of the dict, in key
order (each array row by row), into one new 1-D vector;
``unflatten_head(vec, like)`` cuts a vector (N,) back into a new dict with
the keys and shapes of ``like`` holding **copies**, not views of ``vec``:
CMA-ES reuses and changes its vectors (its mean moves in place), and a head
made of views would change with them. Neither function changes its input.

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
            expected, pieces = [], {}
            for k in shapes:  # key order, each array row by row
                pieces[k] = (len(expected), len(expected) + params[k].size)
                expected.extend(params[k].ravel().tolist())
            flat = flatten(params)
            assert_close(flat, np.array(expected), "flat vector")
            flat[:] = 0.0   # the flat vector is CMA-ES's to change: the network must not change
            for k in shapes:
                assert_close(params[k].ravel(), np.array(expected[slice(*pieces[k])]),
                             f"params[{k!r}] after writing into flatten's vector (copy it)")
            vec = rng.standard_normal(len(expected))
            kept = vec.copy()
            mine = unflatten(vec, params)
            assert list(mine) == list(shapes), "same keys, same order"
            vec += 1.0      # CMA-ES moves its vector in place: the head must not move with it
            for k, shape in shapes.items():
                assert not np.shares_memory(mine[k], vec), f"unflatten: {k!r} is a view of vec"
                assert_close(mine[k], kept[slice(*pieces[k])].reshape(shape), k)
    return run_check("flatten and unflatten the head", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
