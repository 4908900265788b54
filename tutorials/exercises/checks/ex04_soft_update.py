"""The check of ex04: the soft update against its formula, and in place."""

import numpy as np

from checking import assert_close

NAME = "soft target update"
FUNCTIONS = ("soft_update",)
SEED = 3
CASES = (0.001, 0.5, 1.0)                       # τ
SHAPES = {"W0": (3, 4), "b0": (4,)}


def compare(soft_update, seed=SEED, cases=CASES, shapes=SHAPES):
    rng = np.random.default_rng(seed)
    for tau in cases:
        online = {k: rng.standard_normal(shape) for k, shape in shapes.items()}
        target = {k: rng.standard_normal(v.shape) for k, v in online.items()}
        mine = {k: v.copy() for k, v in target.items()}
        arrays = dict(mine)
        soft_update(mine, online, tau)
        for k in online:
            assert mine[k] is arrays[k], "update the arrays in place"
            assert_close(mine[k], tau * online[k] + (1 - tau) * target[k], k)
