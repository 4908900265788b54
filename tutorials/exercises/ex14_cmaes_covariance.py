"""Exercise 14 — CMA-ES: the covariance update (rank-one, rank-μ, h_σ).

Task: given the covariance C (n, n) = B D² Bᵀ (B, D as in ex13), the old
path p_c (n,), the generation's steps Y_sorted (λ, n), best first, the
*updated* step-size path p_σ (n,) and the generation count g ≥ 1 (this
generation included), return ``(new_p_c, new_C, h_sigma)``:

    ⟨y⟩_w = Σ_{i ≤ μ} w_i y_i                                           [H16 eq. 41]
    h_σ = 1 if ‖p_σ‖ / sqrt(1 − (1 − c_σ)^(2g)) < (1.4 + 2/(n+1)) E‖N(0, I)‖,
          else 0                                                      [H16 p. 28]
    p_c ← (1 − c_c) p_c + h_σ sqrt(c_c (2 − c_c) μ_eff) ⟨y⟩_w             [H16 eq. 45]
    w°_i = w_i if w_i ≥ 0, else w_i · n / ‖C^{-1/2} y_i‖²                [H16 eq. 46]
    δ(h_σ) = (1 − h_σ) c_c (2 − c_c)                                    [H16 p. 28]
    C ← (1 + c₁ δ(h_σ) − c₁ − c_μ Σ_{j=1..λ} w_j) C     (all λ weights: the sum is below 1)
        + c₁ p_c p_cᵀ                      (rank-one, with the NEW p_c)
        + c_μ Σ_{i=1..λ} w°_i y_i y_iᵀ      (rank-μ, all λ: the negative
                                           weights make it "active")   [H16 eq. 47]

with C^{-1/2} = B diag(1/D) Bᵀ (D's entries between 0.01 and 10 here, each
as it is; a step y_i may be 1e-150 long: no floor on ‖C^{-1/2} y_i‖²). ``s``
holds s.weights (λ,) (the first μ = s.mu, not always λ // 2, positive,
summing to 1; the others negative), s.mu, s.mu_eff, s.c_c, s.c_1, s.c_mu,
s.c_sigma, s.chi_n = E‖N(0, I)‖ (read it, do not recompute it: the check
gives the exact value, the package [H16]'s approximation). h_sigma is the
number 0 or 1 (an int or a float, not a bool); its correction sqrt(1 − (1 −
c_σ)^(2g)) holds at every g (at g = 30 it is 1 − 2.5e-10, not 1: the check
puts paths that close to the threshold). Leave the inputs as they were (the
caller's C and p_c too: compute into new arrays). new_p_c is (n,) and new_C
(n, n), for n = 1 too.

Run ``python ex14_cmaes_covariance.py`` to check against the equations written
out term by term in ``checks/ex14_cmaes_covariance.py`` (exit code 0 on PASS, 1
on FAIL).
"""

import sys

import numpy as np


def covariance_update(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    # ---- your code here: return new_p_c, new_C, h_sigma ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex14_cmaes_covariance.py

    sys.exit(self_check("ex14_cmaes_covariance", covariance_update))
