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
    of about 1e6 and 1e-13, 1e306 and 1e-306 too, a batch of ``big_batch`` rows near 1e8 (no
    other arithmetic for large batches), and the ends of float64: gradients up to 1.6e308 and
    subnormal ones down to 5e-324 (no clipping, no small values flushed to 0, at any size)."""
    for where, offset, dz_scale, batch in (
            ("normal values", 0.0, 1.0, 5), ("x near 1e8", 1e8, 1.0, 5),
            ("dz of about 1e6", 0.0, 1e6, 5), ("dz of about 1e-13", 0.0, 1e-13, 5),
            ("dz of about 1e306", 0.0, 1e306, 5), ("dz of about 1e-306", 0.0, 1e-306, 5),
            (f"a batch of {big_batch}, x near 1e8", 1e8, 1.0, big_batch)):
        x = offset + (rng.uniform(0, 4, (batch, 3)) if offset else rng.standard_normal((batch, 3)))
        W, dz = rng.standard_normal((3, 2)), rng.standard_normal((batch, 2)) * dz_scale
        hint = "compute in float64, no step in float32" if dz_scale == 1 else KEEP
        against_exact_sums(dense_backward, x, W, dz, where, hint)
    # the ends of float64: gradients up to 1.6e308 (finite: the largest float is 1.8e308), and
    # subnormal ones down to 5e-324, the smallest float above 0 (x, W small integers, dz
    # multiples of 5e-324: every product and sum is exact in float64)
    x, W = rng.uniform(0.95, 1.0, (2, 3)), rng.uniform(-0.4, 0.4, (3, 2))
    against_exact_sums(dense_backward, x, W, rng.uniform(0.8, 0.85, (2, 2)) * 1e308,
                       "dz of about 0.8e308, dW and db up to 1.6e308", KEEP)
    x, W = rng.integers(-3, 4, (4, 3)).astype(float), rng.integers(-3, 4, (3, 2)).astype(float)
    against_exact_sums(dense_backward, x, W, rng.integers(0, 6, (4, 2)) * 5e-324,
                       "dz subnormal, multiples of 5e-324", KEEP)


KEEP = "keep every value: no clipping, no small values flushed to 0"


def against_exact_sums(dense_backward, x, W, dz, where, hint):
    """dW, db, dx on (x, W, dz) against their sums in fractions: off by no more than float64's
    rounding of them (1e-12 of the sum of the terms' sizes, taken in fractions too)."""
    mine = call_keeping_inputs(dense_backward, (x, W, dz), "x W dz")
    X, Wf, DZ = (np.vectorize(Fraction, otypes=[object])(a) for a in (x, W, dz))
    sums = (X.T @ DZ, DZ.sum(axis=0), DZ @ Wf.T)                 # in fractions: exact
    sizes = (abs(X).T @ abs(DZ), abs(DZ).sum(axis=0), abs(DZ) @ abs(Wf).T)
    for name, grad, exact, size in zip(("dW", "db", "dx"), mine, sums, sizes):
        dtype = np.asarray(grad).dtype
        assert dtype == np.float64, f"{name} has dtype {dtype}: the inputs are float64, keep it"
        assert np.shape(grad) == exact.shape, \
            f"{name} has shape {np.shape(grad)}, the reference {exact.shape}"
        assert np.all(np.isfinite(grad)), f"{name} ({where}) is not finite: {hint}"
        G = np.vectorize(Fraction, otypes=[object])(grad)
        off = max((abs(g - e) / z if z else abs(g - e) for g, e, z in
                   zip(G.ravel(), exact.ravel(), size.ravel())), default=0)
        assert off <= Fraction(1, 10 ** 12), (
            f"{name} ({where}) is off the exact sums by {float(off):.2g} × the sum of the "
            "terms' sizes, more than float64's rounding (1e-12): " + hint)

