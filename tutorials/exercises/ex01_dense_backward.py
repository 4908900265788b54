"""Exercise 1 — the backward pass of a dense layer.

Task: a dense layer computes z = x @ W + b for a batch x of shape (B, n_in).
Given dz = ∂loss/∂z of shape (B, n_out), return the gradients
(dW, db, dx) with shapes (n_in, n_out), (n_out,), (B, n_in).

Run ``python ex01_dense_backward.py`` to check your answer against central
finite differences of loss = Σ dz · z on seeded random inputs (exit code 0 on
PASS, 1 on FAIL).
"""

import sys

import numpy as np

from checking import assert_close_fd, numeric_gradient, run_check


def dense_backward(x, W, dz):
    # ---- your code here: return dW, db, dx ----
    raise NotImplementedError


def check(fn=dense_backward) -> bool:
    def compare():
        rng = np.random.default_rng(0)
        for n_in, n_out, batch in ((3, 4, 5), (7, 2, 1), (5, 5, 8)):
            x, W = rng.standard_normal((batch, n_in)), rng.standard_normal((n_in, n_out))
            b, dz = rng.standard_normal(n_out), rng.standard_normal((batch, n_out))
            loss = lambda: float(np.sum(dz * (x @ W + b)))  # noqa: E731  ∂loss/∂z = dz
            dW_s, db_s, dx_s = fn(x, W, dz)
            assert_close_fd(dW_s, numeric_gradient(loss, W), "dW")
            assert_close_fd(db_s, numeric_gradient(loss, b), "db")
            assert_close_fd(dx_s, numeric_gradient(loss, x), "dx")
    return run_check("dense layer backward", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
