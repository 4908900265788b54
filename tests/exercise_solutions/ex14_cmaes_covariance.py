"""ex14: [H16] eqs. 45–47 with h_σ and the active (negative-weight) rank-μ update."""

import math

import numpy as np


def _update(C, B, D, p_c, Y, p_sigma, g, s, *, correct=True, stall=True, delta_h=True,
            w_circ=True, sum_w=True, mu_eff=True, new_path=True, all_lambda=True):
    n = p_c.size
    y_w = s.weights[:s.mu] @ Y[:s.mu]                                          # eq. 41
    norm = np.linalg.norm(p_sigma) / (math.sqrt(1 - (1 - s.c_sigma) ** (2 * g)) if correct else 1)
    h_sigma = int(norm < (1.4 + 2 / (n + 1)) * s.chi_n)                          # p. 28
    h = h_sigma if stall else 1
    new_p_c = (1 - s.c_c) * p_c + h * math.sqrt(
        s.c_c * (2 - s.c_c) * (s.mu_eff if mu_eff else 1.0)) * y_w             # eq. 45
    Z = (Y @ B) / D                                                            # D⁻¹ Bᵀ y_i, rows
    mahalanobis_sq = np.sum(Z * Z, axis=1)                                     # ‖C^{-1/2} y_i‖²
    w = s.weights.copy()
    if w_circ:
        w = np.where(w >= 0, w, w * n / mahalanobis_sq)                        # eq. 46
    if not all_lambda:
        w[s.mu:] = 0.0
    dh = (1 - h_sigma) * s.c_c * (2 - s.c_c) if delta_h else 0.0
    decay = 1 + s.c_1 * dh - s.c_1 - s.c_mu * (s.weights.sum() if sum_w else 1.0)
    rank_one = np.outer(new_p_c, new_p_c) if new_path else np.outer(p_c, p_c)
    new_C = decay * C + s.c_1 * rank_one + s.c_mu * (Y.T * w) @ Y              # eq. 47
    return new_p_c, new_C, h_sigma


def covariance_update(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    return _update(C, B, D, p_c, Y_sorted, p_sigma, generation, s)


def _variant(**how):
    return lambda *args: _update(*args, **how)


SOLUTION = (covariance_update,)

WRONG = {
    "h_σ without the 1/sqrt(1 − (1 − c_σ)^(2g)) correction": (_variant(correct=False),),
    "h_σ left out of the p_c update": (_variant(stall=False),),
    "δ(h_σ) left out of the decay": (_variant(delta_h=False),),
    "negative weights used as they are (no w°)": (_variant(w_circ=False),),
    "decay 1 − c₁ − c_μ (Σ w_j taken as 1)": (_variant(sum_w=False),),
    "sqrt(μ_eff) forgotten in p_c": (_variant(mu_eff=False),),
    "rank-one term with the old p_c": (_variant(new_path=False),),
    "rank-μ over the μ best only": (_variant(all_lambda=False),),
}
