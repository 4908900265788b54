"""The check of ex13: [H16] eqs. 38–40 written out candidate by candidate, for two generations
drawn one after the other from the same rng (the first must take exactly its λ × n draws, and
must not change when the second is drawn), λ = 1 and n = 1 among them."""

import numpy as np

from checking import assert_close

NAME = "CMA-ES sampling"
FUNCTIONS = ("sample_population",)
SEED = 13
GENERATIONS = 64                                    # no pool of buffers used in turn either
CASES = ((4, 7, 0.3), (2, 6, 2.5), (6, 9, 1.0),    # (n, λ, σ)
         (3, 1, 0.5), (1, 4, 0.8))                 # one candidate; one dimension


def reference(mean, sigma, B, D, lam, rng):
    """Eqs. 38–40, one candidate and one coordinate at a time."""
    n = len(mean)
    Z = rng.standard_normal((lam, n))                           # [H16 eq. 38]
    Y, X = np.zeros((lam, n)), np.zeros((lam, n))
    for k in range(lam):
        for i in range(n):
            Y[k, i] = sum(B[i, j] * D[j] * Z[k, j] for j in range(n))   # [H16 eq. 39]
            X[k, i] = mean[i] + sigma * Y[k, i]                          # [H16 eq. 40]
    return Y, X


def compare(sample_population, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for i, (n, lam, sigma) in enumerate(cases):
        B = np.linalg.qr(rng.standard_normal((n, n)))[0]    # a rotation, not symmetric
        D = rng.uniform(0.2, 3.0, n)                        # axes of different lengths
        if i == 0 and n > 1:                                # the task's ends: 0.01 and 10
            D[:2] = 0.01, 10.0
        mean = rng.standard_normal(n)
        run_seed = int(rng.integers(1 << 30))
        mine_rng, reference_rng = np.random.default_rng(run_seed), np.random.default_rng(run_seed)
        returned = []
        for generation in ("", *[", the next generation from the same rng: draw exactly "
                                 "rng.standard_normal((λ, n)) per generation, nothing more"]
                           * (GENERATIONS - 1)):
            Y, X = sample_population(mean, sigma, B, D, lam, mine_rng)
            returned.append((Y, X, np.copy(Y), np.copy(X)))
            Y_ref, X_ref = reference(mean, sigma, B, D, lam, reference_rng)
            assert np.shape(Y) == (lam, n) and np.shape(X) == (lam, n), \
                f"Y and X must be (λ, n) = {(lam, n)}, got {np.shape(Y)} and {np.shape(X)}"
            assert_close(Y, Y_ref, f"Y = B D Z (n = {n}, λ = {lam}{generation})")
            assert_close(X, X_ref, f"X = m + σ Y (n = {n}, λ = {lam}, σ = {sigma}{generation})")
        (Y1, X1, Y1_then, X1_then), *later = returned
        for name, first, then, part in (("Y", Y1, Y1_then, 0), ("X", X1, X1_then, 1)):
            assert np.array_equal(first, then) and not any(
                np.shares_memory(first, generation[part]) for generation in later), (
                f"{name} of the first generation changed when the next ones were sampled (n = "
                f"{n}, λ = {lam}): return new arrays at every call (no buffer kept between "
                "calls, nor a few used in turn)")
