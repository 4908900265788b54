"""Exercise 9 — the head θ_a as one flat vector, and back.

CMA-ES searches over one vector; the network wants a dict of arrays. Task:
``flatten_head(params)`` concatenates every array of the dict, in key
order, into one 1-D vector; ``unflatten_head(vec, like)`` cuts a vector back
into a new dict with the keys and shapes of ``like``.

Run ``python ex09_flatten_head.py`` to check against
``mini_drlcma.mlp.flatten`` / ``unflatten``.
"""

import numpy as np

from checking import assert_close, run_check


def flatten_head(params):
    # ---- your code here ----
    raise NotImplementedError


def unflatten_head(vec, like):
    # ---- your code here ----
    raise NotImplementedError


def check(flatten=flatten_head, unflatten=unflatten_head) -> bool:
    from mini_drlcma import mlp

    def compare():
        rng = np.random.default_rng(9)
        for sizes in ([2, 64, 64, 4], [3, 5]):
            params = mlp.MLP(sizes).init(rng)
            assert_close(flatten(params), mlp.flatten(params), "flat vector")
            vec = rng.standard_normal(mlp.flatten(params).size)
            mine, ref = unflatten(vec, params), mlp.unflatten(vec, like=params)
            assert list(mine) == list(ref), "same keys, same order"
            for k in ref:
                assert_close(mine[k], ref[k], k)
    return run_check("flatten and unflatten the head", compare)


if __name__ == "__main__":
    check()
