"""The check of ex01: dW, db, dx against central finite differences of loss = Σ dz · z."""

import numpy as np

from checking import assert_close_fd, numeric_gradient

NAME = "dense layer backward"
FUNCTIONS = ("dense_backward",)
SEED = 0
CASES = ((3, 4, 5), (7, 2, 1), (5, 5, 8))      # (n_in, n_out, batch)


def compare(dense_backward, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for n_in, n_out, batch in cases:
        x, W = rng.standard_normal((batch, n_in)), rng.standard_normal((n_in, n_out))
        b, dz = rng.standard_normal(n_out), rng.standard_normal((batch, n_out))
        loss = lambda: float(np.sum(dz * (x @ W + b)))  # noqa: E731  ∂loss/∂z = dz
        dW_s, db_s, dx_s = dense_backward(x, W, dz)
        assert_close_fd(dW_s, numeric_gradient(loss, W), "dW")
        assert_close_fd(db_s, numeric_gradient(loss, b), "db")
        assert_close_fd(dx_s, numeric_gradient(loss, x), "dx")
