"""The check of ex01: dW, db, dx against central finite differences of loss = Σ dz · z."""

import numpy as np

from checking import assert_close_fd, call_keeping_inputs, numeric_gradient, off_by_a_factor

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
        mine = call_keeping_inputs(dense_backward, (x, W, dz), "x W dz")
        known = {-1: "the sign", 1 / batch: "a mean over the batch, where the loss sums it"}
        for name, grad, array in zip(("dW", "db", "dx"), mine, (W, b, x)):
            numeric = numeric_gradient(loss, array)
            assert_close_fd(grad, numeric, name + off_by_a_factor(grad, numeric, known))
