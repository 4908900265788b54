"""Exercise 1 — the backward pass of a dense layer.

Task: a dense layer computes z = x @ W + b for a batch x of shape (B, n_in).
Given dz = ∂loss/∂z of shape (B, n_out), return the gradients (dW, db, dx)
with shapes (n_in, n_out), (n_out,), (B, n_in). The inputs are float64, as
everywhere in the package; compute in float64, every step, at every batch
size (an empty batch, B = 0, too), and return float64 (float32 keeps about 7
digits; near 1e8, none after the point), every value as it comes (no
clipping, no small values flushed to 0: a gradient may be 1.6e308, or
subnormal, down to 5e-324).

Run ``python ex01_dense_backward.py`` to check your answer against central
finite differences of loss = Σ dz · z on seeded random inputs, and against
the exact sums, to float64's rounding, on normal values, on batches near 1e8
(of 5 and of 300 rows) and on gradients from 5e-324 to 1.6e308 (exit code 0
on PASS, 1 on FAIL). """

import sys

import numpy as np


def dense_backward(x, W, dz):
    # ---- your code here: return dW, db, dx ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex01_dense_backward.py

    sys.exit(self_check("ex01_dense_backward", dense_backward))
