"""The check of ex14: [H16] eqs. 45–47 and h_σ written out term by term."""

import math
from types import SimpleNamespace

import numpy as np

from checking import assert_close

NAME = "CMA-ES covariance update"
FUNCTIONS = ("covariance_update",)
SEED = 14
# (n, λ, g, ‖p_σ‖ / E‖N(0, I)‖): at g = 1 the path is short but h_σ = 0 only through
# the 1/sqrt(1 − (1 − c_σ)^(2g)) correction; then h_σ = 1, a long path (h_σ = 0), h_σ = 1
CASES = ((4, 8, 1, 1.5), (3, 7, 30, 0.8), (5, 9, 3, 4.0), (2, 6, 50, 1.9))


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


def compare(covariance_update, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for n, lam, g, length in cases:
        s = strategy(n, lam)
        B = np.linalg.qr(rng.standard_normal((n, n)))[0]
        D = rng.uniform(0.4, 2.0, n)
        C = B @ np.diag(D ** 2) @ B.T
        p_c, Y = rng.standard_normal(n), rng.standard_normal((lam, n)) * D
        p_sigma = rng.standard_normal(n)
        p_sigma *= length * s.chi_n / np.linalg.norm(p_sigma)
        args = (C, B, D, p_c, Y, p_sigma, g, s)
        new_p_c, new_C, h_sigma = covariance_update(*[a.copy() if isinstance(a, np.ndarray)
                                                      else a for a in args])
        expected = reference(*args)
        what = f"(n = {n}, g = {g}, ‖p_σ‖ = {length} E‖N(0, I)‖)"
        assert h_sigma == expected[2], f"h_sigma {what}: {h_sigma}, expected {expected[2]}"
        assert_close(new_p_c, expected[0], f"p_c {what}")
        assert_close(new_C, expected[1], f"C {what}")
