"""The check of ex09: the flat layout written out, and copies both ways."""

import numpy as np

from checking import assert_close

NAME = "flatten and unflatten the head"
FUNCTIONS = ("flatten_head", "unflatten_head")
SEED = 9
CASES = ({"W0": (2, 3), "b0": (3,), "gain0": (3,), "W1": (3, 4), "b1": (4,)},
         {"W0": (3, 5), "b0": (5,)})            # the heads' shapes, in their key order


def compare(flatten_head, unflatten_head, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for shapes in cases:
        params = {k: rng.standard_normal(shape) for k, shape in shapes.items()}
        expected, pieces = [], {}
        for k in shapes:  # key order, each array row by row
            pieces[k] = (len(expected), len(expected) + params[k].size)
            expected.extend(params[k].ravel().tolist())
        flat = flatten_head(params)
        assert_close(flat, np.array(expected), "flat vector")
        flat[:] = 0.0   # the flat vector is CMA-ES's to change: the network must not change
        for k in shapes:
            assert_close(params[k].ravel(), np.array(expected[slice(*pieces[k])]),
                         f"params[{k!r}] after writing into flatten's vector (copy it)")
        vec = rng.standard_normal(len(expected))
        kept = vec.copy()
        mine = unflatten_head(vec, params)
        assert list(mine) == list(shapes), "same keys, same order"
        vec += 1.0      # CMA-ES moves its vector in place: the head must not move with it
        for k, shape in shapes.items():
            assert not np.shares_memory(mine[k], vec), f"unflatten: {k!r} is a view of vec"
            assert_close(mine[k], kept[slice(*pieces[k])].reshape(shape), k)
