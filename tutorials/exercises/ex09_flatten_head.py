"""Exercise 9 — the head θ_a as one flat vector, and back.

CMA-ES searches over one vector; the network wants a dict of arrays. Task:
``flatten_head(params)`` concatenates every array of the dict, in key
order (each array row by row), into one new 1-D vector;
``unflatten_head(vec, like)`` cuts a vector (N,) back into a new dict with
the keys and shapes of ``like`` holding **copies**, not views of ``vec``:
CMA-ES reuses and changes its vectors (its mean moves in place), and a head
made of views would change with them. The copies keep ``vec``'s dtype
(float64 from CMA-ES) whatever the dtype of ``like``, which gives only the
keys and shapes. An array may be 0-d (a scalar parameter, as in ex04): its
piece is a 0-d array too, not a NumPy scalar. Every call returns new,
writable arrays of its own (no buffer kept between calls: a second call must
not change what the first returned). Neither function changes its input.

Run ``python ex09_flatten_head.py`` to check against the layout written out in
``checks/ex09_flatten_head.py`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def flatten_head(params):
    # ---- your code here ----
    raise NotImplementedError


def unflatten_head(vec, like):
    # ---- your code here ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex09_flatten_head.py

    sys.exit(self_check("ex09_flatten_head", flatten_head, unflatten_head))
