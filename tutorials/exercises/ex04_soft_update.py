"""Exercise 4 — DDPG's soft target update.

Task: update every array of ``target`` **in place**: θ⁻ ← τ θ + (1 − τ) θ⁻,
where ``online`` holds θ (same keys and shapes). Return nothing.

Run ``python ex04_soft_update.py`` to check it against the formula, written out in
``check`` (``mini_drlcma.ddpg.soft_update`` does the same on a whole network's
flat parameter vector).
"""

import sys

import numpy as np

from checking import assert_close, run_check


def soft_update(target, online, tau):
    # ---- your code here (in place) ----
    raise NotImplementedError


def check(fn=soft_update) -> bool:
    def compare():
        rng = np.random.default_rng(3)
        for tau in (0.001, 0.5, 1.0):
            online = {"W0": rng.standard_normal((3, 4)), "b0": rng.standard_normal(4)}
            target = {k: rng.standard_normal(v.shape) for k, v in online.items()}
            mine = {k: v.copy() for k, v in target.items()}
            arrays = dict(mine)
            fn(mine, online, tau)
            for k in online:
                assert mine[k] is arrays[k], "update the arrays in place"
                assert_close(mine[k], tau * online[k] + (1 - tau) * target[k], k)
    return run_check("soft target update", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
