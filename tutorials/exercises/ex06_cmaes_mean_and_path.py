"""Exercise 6 — CMA-ES: recombination and the step-size evolution path.

Task: given the population's steps Y_sorted (λ, n), best first, where
y_i = (x_i − m)/σ, return (new_mean, new_p_sigma):

    ⟨y⟩_w = Σ_{i ≤ μ} w_i y_i                                   [H16 eq. 41]
    m ← m + c_m σ ⟨y⟩_w                                         [H16 eq. 42]
    p_σ ← (1 − c_σ) p_σ + sqrt(c_σ (2 − c_σ) μ_eff) C^{-1/2} ⟨y⟩_w   [H16 eq. 43]

with C^{-1/2} = B diag(1/D) Bᵀ (B (n, n): orthonormal eigenvectors of C in
its columns, D (n,): square roots of its eigenvalues, each between 0.01 and
10 here, a condition of C up to 1e6, every one as it is: no floor). ``s``
holds the strategy constants s.weights (λ,) (the first μ positive, the rest
≤ 0 and not used here; used as they are, never renormalised: the check's sum
to 0.8, 0.95, 1 − 1e-7 or 1), s.mu (μ, not always λ // 2), s.c_m, s.c_sigma
(not always [H16]'s default), s.mu_eff. The default c_m is 1; the check uses
c_m ≠ 1, μ ≠ λ // 2 and other c_σ, so do not leave them out: read each from
s. σ is the sigma given (the check's differ by case), and both results are
(n,) arrays, for n = 1 too.

Run ``python ex06_cmaes_mean_and_path.py`` to check against the three equations
written out term by term in ``checks/ex06_cmaes_mean_and_path.py`` (exit code 0
on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B, D):
    # ---- your code here: return new_mean, new_p_sigma ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex06_cmaes_mean_and_path.py

    sys.exit(self_check("ex06_cmaes_mean_and_path", mean_and_path))
