"""The check of ex01: dW, db, dx against central finite differences of loss = Σ dz · z, and
exactly on a batch near 1e8 (whole numbers, which float64 holds exactly and float32 does not);
the gradients float64, as the inputs are."""

import numpy as np

from checking import assert_close, assert_close_fd, call_keeping_inputs, numeric_gradient, off_by_a_factor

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
    near_1e8(dense_backward, rng)


def near_1e8(dense_backward, rng):
    """x = 1e8 + whole numbers 0–3, W and dz whole numbers: every product and sum is a whole
    number below 2**53, so float64 gives the gradients exactly (the reference is computed with
    Python's integers); float32 holds 1e8 + k only to a multiple of 8."""
    x = 1e8 + rng.integers(0, 4, (5, 3)).astype(float)
    W = rng.integers(-2, 3, (3, 2)).astype(float)
    dz = rng.choice([-1.0, 1.0], (5, 2))
    mine = call_keeping_inputs(dense_backward, (x, W, dz), "x W dz")
    ints = lambda a: a.astype(np.int64).tolist()  # noqa: E731
    X, Wi, DZ = ints(x), ints(W), ints(dz)
    exact = ([[sum(X[b][i] * DZ[b][o] for b in range(5)) for o in range(2)] for i in range(3)],
             [sum(DZ[b][o] for b in range(5)) for o in range(2)],
             [[sum(DZ[b][o] * Wi[i][o] for o in range(2)) for i in range(3)] for b in range(5)])
    for name, grad, reference in zip(("dW", "db", "dx"), mine, exact):
        dtype = np.asarray(grad).dtype
        assert dtype == np.float64, f"{name} has dtype {dtype}: the inputs are float64, keep it"
        assert_close(grad, np.array(reference, dtype=float),
                     f"{name} (x = 1e8 + whole numbers: compute in float64, float32 keeps "
                     "about 7 digits)")
