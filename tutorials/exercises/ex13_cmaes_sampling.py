"""Exercise 13 — CMA-ES: sampling a generation from N(m, σ² C).

With C = B D² Bᵀ (B (n, n): orthonormal eigenvectors of C in its columns,
D (n,): square roots of the eigenvalues), a generation of λ candidates is

    z_k ~ N(0, I)                                               [H16 eq. 38]
    y_k = B D z_k        ~ N(0, C)                              [H16 eq. 39]
    x_k = m + σ y_k      ~ N(m, σ² C)                           [H16 eq. 40]

Task: return ``(Y, X)``, both (λ, n), row k holding y_k and x_k. Draw all
the z_k in ONE call, Z = rng.standard_normal((lam, n)) (row k is z_k), so
that your numbers and the check's match. (D z_k scales the coordinates, B
then rotates them.)

Run ``python ex13_cmaes_sampling.py`` to check against the three equations
written out candidate by candidate in ``check`` (exit code 0 on PASS, 1 on
FAIL).
"""

import sys

import numpy as np

from checking import assert_close, run_check


def sample_population(mean, sigma, B, D, lam, rng):
    # ---- your code here: return Y, X ----
    raise NotImplementedError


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


def check(fn=sample_population) -> bool:
    def compare():
        rng = np.random.default_rng(13)
        for n, lam, sigma in ((4, 7, 0.3), (2, 6, 2.5), (6, 9, 1.0)):
            B = np.linalg.qr(rng.standard_normal((n, n)))[0]    # a rotation, not symmetric
            D = rng.uniform(0.2, 3.0, n)                        # axes of different lengths
            mean = rng.standard_normal(n)
            seed = int(rng.integers(1 << 30))
            Y, X = fn(mean, sigma, B, D, lam, np.random.default_rng(seed))
            Y_ref, X_ref = reference(mean, sigma, B, D, lam, np.random.default_rng(seed))
            assert np.shape(Y) == (lam, n) and np.shape(X) == (lam, n), \
                f"Y and X must be (λ, n) = {(lam, n)}, got {np.shape(Y)} and {np.shape(X)}"
            assert_close(Y, Y_ref, f"Y = B D Z (n = {n}, λ = {lam})")
            assert_close(X, X_ref, f"X = m + σ Y (n = {n}, λ = {lam}, σ = {sigma})")
    return run_check("CMA-ES sampling", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
