"""Exercise 4 — DDPG's soft target update.

Task: update every array of ``target`` **in place**: θ⁻ ← τ θ + (1 − τ) θ⁻
for the τ given, a number in (0, 1] (a small step is a step too: τ may be
1e-310, subnormal, and on a θ⁻ of 0 a step of any size shows, down to the
smallest float, 5e-324: no flushing), where ``online`` holds θ (the same keys, not always in the same
order, and the same shapes; an array may be 0-d, a scalar parameter). The
two hold separate arrays (the target network starts as a copy of the online
one). Return nothing.

Run ``python ex04_soft_update.py`` to check it against the formula, written out
in ``checks/ex04_soft_update.py`` (``mini_drlcma.ddpg.soft_update`` does the
same on a whole network's flat parameter vector).
"""

import sys

import numpy as np


def soft_update(target, online, tau):
    # ---- your code here (in place) ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex04_soft_update.py

    sys.exit(self_check("ex04_soft_update", soft_update))
