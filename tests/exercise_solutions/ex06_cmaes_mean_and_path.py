"""ex06: [H16] eqs. 41–43."""

import math


def _mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B, D, *, c_m=None, weights_upto=None,
                   inv=lambda D: 1 / D, mu_eff=None, decay=True):
    mu = s.mu if weights_upto is None else weights_upto
    y_w = s.weights[:mu] @ Y_sorted[:mu]                          # eq. 41: (μ,) @ (μ, n)
    new_mean = mean + (s.c_m if c_m is None else c_m) * sigma * y_w  # eq. 42
    c_inv_half_y_w = B @ (inv(D) * (B.T @ y_w))                   # B diag(1/D) Bᵀ ⟨y⟩_w
    mu_eff = s.mu_eff if mu_eff is None else mu_eff
    old = (1 - s.c_sigma) * p_sigma if decay else p_sigma
    new_path = old + math.sqrt(s.c_sigma * (2 - s.c_sigma) * mu_eff) * c_inv_half_y_w  # eq. 43
    return new_mean, new_path


def mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B, D):
    return _mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B, D)


SOLUTION = (mean_and_path,)

WRONG = {
    "c_m dropped": (lambda *a: _mean_and_path(*a, c_m=1.0),),
    "all λ weights recombined (the negative ones too)":
        (lambda *a: _mean_and_path(*a, weights_upto=len(a[3])),),
    "C^{-1/2} as B diag(1/D²) Bᵀ (C^{-1})": (lambda *a: _mean_and_path(*a, inv=lambda D: 1 / D ** 2),),
    "C^{-1/2} as B diag(D) Bᵀ (C^{1/2})": (lambda *a: _mean_and_path(*a, inv=lambda D: D),),
    "sqrt(μ_eff) forgotten": (lambda *a: _mean_and_path(*a, mu_eff=1.0),),
    "the path not decayed by 1 − c_σ": (lambda *a: _mean_and_path(*a, decay=False),),
    "σ forgotten in the mean's step":
        (lambda m, sigma, *rest: (_mean_and_path(m, 1.0, *rest)[0],
                                  _mean_and_path(m, sigma, *rest)[1]),),
}
