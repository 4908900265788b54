"""The check of ex01: dW, db, dx against central finite differences of loss = Σ dz · z, and
against their sums computed exactly, to float64's rounding, on a batch of normal values, on
one near 1e8 (float32 anywhere is off by far more), on dz from 1e-306 to 1e306 and on a large
batch; the gradients float64, as the inputs are."""

from fractions import Fraction

import numpy as np

from checking import assert_close_fd, call_keeping_inputs, numeric_gradient, off_by_a_factor

NAME = "dense layer backward"
FUNCTIONS = ("dense_backward",)
SEED = 0
CASES = ((3, 4, 5), (7, 2, 1), (5, 5, 8), (4, 1, 3))      # (n_in, n_out, batch)
EMPTY = (3, 2, 0)                                         # B = 0, after the other cases


def compare(dense_backward, seed=SEED, cases=CASES, big_batch=300):
    rng = np.random.default_rng(seed)
    by_finite_differences(dense_backward, rng, cases)
    exactly(dense_backward, rng, big_batch)
    by_finite_differences(dense_backward, rng, (EMPTY,))


def by_finite_differences(dense_backward, rng, cases):
    """dW, db, dx against central finite differences of loss = Σ dz · z."""
    for n_in, n_out, batch in cases:
        x, W = rng.standard_normal((batch, n_in)), rng.standard_normal((n_in, n_out))
        b, dz = rng.standard_normal(n_out), rng.standard_normal((batch, n_out))
        loss = lambda: float(np.sum(dz * (x @ W + b)))  # noqa: E731  ∂loss/∂z = dz
        mine = call_keeping_inputs(dense_backward, (x, W, dz), "x W dz")
        known = {-1: "the sign"} | ({1 / batch: "a mean over the batch, where the loss sums it"}
                                    if batch else {})
        for name, grad, array in zip(("dW", "db", "dx"), mine, (W, b, x)):
            numeric = numeric_gradient(loss, array)
            assert_close_fd(grad, numeric, name + off_by_a_factor(grad, numeric, known)
                            + ("" if batch else " (an empty batch, B = 0)"))


def exactly(dense_backward, rng, big_batch):
    """The gradients against their sums computed exactly (in fractions), on a batch of plain
    normal values and on one near 1e8: each may be off by float64's rounding of those sums,
    not more (1e-12 of the sum of the terms' sizes); a float32 step anywhere is off by about
    1e-7 of it, on x near 1e8 by 4 in every term (float32 holds 1e8 + u to a multiple of 8); dz
    of about 1e6 and 1e-13, 1e306 and 1e-306 too (to the ends of float64's normal range: no
    clipping, no rounding of small values to 0), and a batch of ``big_batch`` rows near 1e8 (no other arithmetic for large batches)."""
    for where, offset, dz_scale, batch in (
            ("normal values", 0.0, 1.0, 5), ("x near 1e8", 1e8, 1.0, 5),
            ("dz of about 1e6", 0.0, 1e6, 5), ("dz of about 1e-13", 0.0, 1e-13, 5),
            ("dz of about 1e306", 0.0, 1e306, 5), ("dz of about 1e-306", 0.0, 1e-306, 5),
            (f"a batch of {big_batch}, x near 1e8", 1e8, 1.0, big_batch)):
        x = offset + (rng.uniform(0, 4, (batch, 3)) if offset else rng.standard_normal((batch, 3)))
        W, dz = rng.standard_normal((3, 2)), rng.standard_normal((batch, 2)) * dz_scale
        mine = call_keeping_inputs(dense_backward, (x, W, dz), "x W dz")
        X, Wf, DZ = (np.vectorize(Fraction, otypes=[object])(a) for a in (x, W, dz))
        sums = (X.T @ DZ, DZ.sum(axis=0), DZ @ Wf.T)                 # in fractions: exact
        sizes = (abs(X).T @ abs(DZ), abs(DZ).sum(axis=0), abs(DZ) @ abs(Wf).T)
        for name, grad, exact, size in zip(("dW", "db", "dx"), mine, sums, sizes):
            dtype = np.asarray(grad).dtype
            assert dtype == np.float64, f"{name} has dtype {dtype}: the inputs are float64, keep it"
            exact, size = exact.astype(float), size.astype(float)
            assert np.shape(grad) == exact.shape, \
                f"{name} has shape {np.shape(grad)}, the reference {exact.shape}"
            off = float(np.max(np.abs(grad - exact) / size))
            hint = "compute in float64, no step in float32" if dz_scale == 1 else \
                "keep every value: no clipping, no small values flushed to 0"
            assert off <= 1e-12, (f"{name} ({where}) is off the exact sums by {off:.2g} × the sum "
                                  "of the terms' sizes, more than float64's rounding (1e-12): "
                                  + hint)

