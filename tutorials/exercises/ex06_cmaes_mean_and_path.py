"""Exercise 6 — CMA-ES: recombination and the step-size evolution path.

Task: given the population's steps Y_sorted (λ, n), best first, where
y_i = (x_i − m)/σ, return (new_mean, new_p_sigma):

    ⟨y⟩_w = Σ_{i ≤ μ} w_i y_i                                   [H16 eq. 41]
    m ← m + c_m σ ⟨y⟩_w                                         [H16 eq. 42]
    p_σ ← (1 − c_σ) p_σ + sqrt(c_σ (2 − c_σ) μ_eff) C^{-1/2} ⟨y⟩_w   [H16 eq. 43]

with C^{-1/2} = B diag(1/D) Bᵀ (B (n, n): orthonormal eigenvectors of C in
its columns, D (n,): square roots of its eigenvalues). ``s`` holds the
strategy constants s.weights (λ,) (the first μ positive, the rest ≤ 0 and
not used here), s.mu, s.c_m, s.c_sigma, s.mu_eff. The default c_m is 1;
the check uses c_m ≠ 1, so do not leave it out.

Run ``python ex06_cmaes_mean_and_path.py`` to check against the three
equations written out term by term in ``check`` (exit code 0 on PASS, 1 on
FAIL).
"""

import math
import sys
from types import SimpleNamespace

import numpy as np

from checking import assert_close, run_check


def mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B, D):
    # ---- your code here: return new_mean, new_p_sigma ----
    raise NotImplementedError


def strategy(lam, n, c_m):
    """Constants shaped like [H16]'s defaults (eqs. 49, 53, 55), with a chosen c_m."""
    mu = lam // 2
    w_prime = math.log((lam + 1) / 2) - np.log(np.arange(1, lam + 1))
    weights = np.where(w_prime >= 0, w_prime / w_prime[:mu].sum(), 0.3 * w_prime)
    mu_eff = weights[:mu].sum() ** 2 / (weights[:mu] ** 2).sum()
    return SimpleNamespace(weights=weights, mu=mu, c_m=c_m, mu_eff=mu_eff,
                           c_sigma=(mu_eff + 2) / (n + mu_eff + 5))


def reference(mean, sigma, p_sigma, Y_sorted, s, B, D):
    """The three equations, term by term."""
    y_w = np.zeros(len(mean))
    for i in range(s.mu):                                       # [H16 eq. 41]
        y_w += s.weights[i] * Y_sorted[i]
    new_mean = mean + s.c_m * sigma * y_w                       # [H16 eq. 42]
    C_inv_half = B @ np.diag(1 / D) @ B.T
    new_path = ((1 - s.c_sigma) * p_sigma
                + math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff) * (C_inv_half @ y_w))  # eq. 43
    return new_mean, new_path


def check(fn=mean_and_path) -> bool:
    def compare():
        rng = np.random.default_rng(5)
        for n, lam, c_m in ((6, 9, 0.7), (3, 6, 1.5), (10, 10, 1.0)):
            s = strategy(lam, n, c_m)
            B = np.linalg.qr(rng.standard_normal((n, n)))[0]    # a rotation, not I
            D = rng.uniform(0.3, 2.0, n)                        # axes of different lengths
            mean, p_sigma = rng.standard_normal(n), rng.standard_normal(n)
            Y_sorted = rng.standard_normal((lam, n))
            args = (mean, 0.7, p_sigma, Y_sorted, s, B, D)
            new_mean, new_path = fn(*args)
            expected_mean, expected_path = reference(*args)
            assert_close(new_mean, expected_mean, f"mean (n = {n}, c_m = {c_m})")
            assert_close(new_path, expected_path, f"p_sigma (n = {n}, c_m = {c_m})")
    return run_check("CMA-ES mean and evolution path", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
