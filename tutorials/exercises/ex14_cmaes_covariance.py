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

with C^{-1/2} = B diag(1/D) Bᵀ. ``s`` holds s.weights (λ,) (the first μ
positive, summing to 1; the others negative), s.mu, s.mu_eff, s.c_c,
s.c_1, s.c_mu, s.c_sigma, s.chi_n = E‖N(0, I)‖. h_sigma is 0 or 1.

Run ``python ex14_cmaes_covariance.py`` to check against the equations written
out term by term in ``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import math
import sys
from types import SimpleNamespace

import numpy as np

from checking import assert_close, run_check


def covariance_update(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    # ---- your code here: return new_p_c, new_C, h_sigma ----
    raise NotImplementedError


def strategy(n, lam):
    """Constants of the shape of [H16]'s (weights eq. 49/53), rates chosen so each term shows."""
    mu = lam // 2
    w_prime = math.log((lam + 1) / 2) - np.log(np.arange(1, lam + 1))
    negative = w_prime < 0
    weights = np.where(negative, 0.6 * w_prime / -w_prime[negative].sum(),
                       w_prime / w_prime[:mu].sum())       # Σ w_j = 1 − 0.6 ≠ 0
    mu_eff = weights[:mu].sum() ** 2 / (weights[:mu] ** 2).sum()
    return SimpleNamespace(weights=weights, mu=mu, mu_eff=mu_eff, c_c=0.35, c_1=0.08,
                           c_mu=0.15, c_sigma=0.3,
                           chi_n=math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n)))


def reference(C, B, D, p_c, Y, p_sigma, g, s):
    """The equations of the task, one term at a time."""
    n, lam = len(p_c), len(Y)
    y_w = sum(s.weights[i] * Y[i] for i in range(s.mu))                          # eq. 41
    threshold = (1.4 + 2 / (n + 1)) * s.chi_n
    h_sigma = 1 if np.linalg.norm(p_sigma) / math.sqrt(1 - (1 - s.c_sigma) ** (2 * g)) < threshold else 0
    new_p_c = (1 - s.c_c) * p_c + h_sigma * math.sqrt(s.c_c * (2 - s.c_c) * s.mu_eff) * y_w  # eq. 45
    C_inv_half = B @ np.diag(1 / D) @ B.T
    rank_mu = np.zeros((n, n))
    for i in range(lam):
        w = s.weights[i]
        if w < 0:                                                                # eq. 46
            w = w * n / np.sum((C_inv_half @ Y[i]) ** 2)
        rank_mu += w * np.outer(Y[i], Y[i])
    delta_h = (1 - h_sigma) * s.c_c * (2 - s.c_c)
    decay = 1 + s.c_1 * delta_h - s.c_1 - s.c_mu * sum(s.weights)
    new_C = decay * C + s.c_1 * np.outer(new_p_c, new_p_c) + s.c_mu * rank_mu    # eq. 47
    return new_p_c, new_C, h_sigma


def check(fn=covariance_update) -> bool:
    def compare():
        rng = np.random.default_rng(14)
        # (n, λ, g, ‖p_σ‖ / E‖N(0, I)‖): at g = 1 the path is short but h_σ = 0 only through
        # the 1/sqrt(1 − (1 − c_σ)^(2g)) correction; then h_σ = 1, a long path (h_σ = 0), h_σ = 1
        for n, lam, g, length in ((4, 8, 1, 1.5), (3, 7, 30, 0.8), (5, 9, 3, 4.0), (2, 6, 50, 1.9)):
            s = strategy(n, lam)
            B = np.linalg.qr(rng.standard_normal((n, n)))[0]
            D = rng.uniform(0.4, 2.0, n)
            C = B @ np.diag(D ** 2) @ B.T
            p_c, Y = rng.standard_normal(n), rng.standard_normal((lam, n)) * D
            p_sigma = rng.standard_normal(n)
            p_sigma *= length * s.chi_n / np.linalg.norm(p_sigma)
            args = (C, B, D, p_c, Y, p_sigma, g, s)
            new_p_c, new_C, h_sigma = fn(*[a.copy() if isinstance(a, np.ndarray) else a
                                           for a in args])
            expected = reference(*args)
            what = f"(n = {n}, g = {g}, ‖p_σ‖ = {length} E‖N(0, I)‖)"
            assert h_sigma == expected[2], f"h_sigma {what}: {h_sigma}, expected {expected[2]}"
            assert_close(new_p_c, expected[0], f"p_c {what}")
            assert_close(new_C, expected[1], f"C {what}")
    return run_check("CMA-ES covariance update", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
