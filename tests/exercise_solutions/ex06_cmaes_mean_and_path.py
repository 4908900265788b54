"""ex06: [H16] eqs. 41–43."""

import math
from types import SimpleNamespace

import numpy as np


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


def _through_C(mean, sigma, p_sigma, Y_sorted, s, B, D):
    """C rebuilt as B D² Bᵀ, its inverse square root from its own eigendecomposition."""
    y_w = np.einsum("i,in->n", s.weights[:s.mu], Y_sorted[:s.mu])
    values, vectors = np.linalg.eigh((B * D ** 2) @ B.T)
    C_inv_half = vectors @ np.diag(values ** -0.5) @ vectors.T
    coefficient = math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff)
    return mean + s.c_m * sigma * y_w, (1 - s.c_sigma) * p_sigma + coefficient * C_inv_half @ y_w


def _positive_weights_loop(mean, sigma, p_sigma, Y_sorted, s, B, D):
    y_w = np.zeros_like(mean)
    for w, y in zip(s.weights, Y_sorted):
        if w > 0:                                 # the first μ
            y_w = y_w + w * y
    z_w = (B.T @ y_w) / D                         # in the eigenbasis, scaled to unit axes
    coefficient = (s.c_sigma * (2 - s.c_sigma) * s.mu_eff) ** 0.5
    return mean + s.c_m * sigma * y_w, (1 - s.c_sigma) * p_sigma + coefficient * (B @ z_w)


def _path_decayed_in_place(mean, sigma, p_sigma, Y_sorted, s, B, D):
    y_w = s.weights[:s.mu] @ Y_sorted[:s.mu]
    p_sigma *= 1 - s.c_sigma                      # the caller's p_σ
    p_sigma += math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff) * (B @ ((B.T @ y_w) / D))
    return mean + s.c_m * sigma * y_w, p_sigma


def _path_from_the_mean_shift(mean, sigma, p_sigma, Y_sorted, s, B, D):
    new_mean = mean + s.c_m * sigma * (s.weights[:s.mu] @ Y_sorted[:s.mu])
    shift = (new_mean - mean) / sigma             # c_m ⟨y⟩_w, not ⟨y⟩_w
    coefficient = math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff)
    return new_mean, (1 - s.c_sigma) * p_sigma + coefficient * (B @ ((B.T @ shift) / D))


def _eigenvectors_as_rows(mean, sigma, p_sigma, Y_sorted, s, B, D):
    return _mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B.T, D)       # Bᵀ diag(1/D) B


def _not_rotated_back(mean, sigma, p_sigma, Y_sorted, s, B, D):
    y_w = s.weights[:s.mu] @ Y_sorted[:s.mu]
    coefficient = math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff)
    return mean + s.c_m * sigma * y_w, (1 - s.c_sigma) * p_sigma + coefficient * (B.T @ y_w) / D


def _weights_renormalised(mean, sigma, p_sigma, Y_sorted, s, B, D):
    w = s.weights[:s.mu] / s.weights[:s.mu].sum()            # the weights made to sum to 1
    return _mean_and_path(mean, sigma, p_sigma, Y_sorted,
                          SimpleNamespace(**{**vars(s), "weights": w}), B, D)


def _c_sigma_recomputed(mean, sigma, p_sigma, Y_sorted, s, B, D):
    c_sigma = (s.mu_eff + 2) / (len(mean) + s.mu_eff + 5)     # [H16]'s default, not s.c_sigma
    y_w = s.weights[:s.mu] @ Y_sorted[:s.mu]
    step = math.sqrt(c_sigma * (2 - c_sigma) * s.mu_eff) * (B @ ((B.T @ y_w) / D))
    return mean + s.c_m * sigma * y_w, (1 - c_sigma) * p_sigma + step


def _renormalised_near_one(mean, sigma, p_sigma, Y_sorted, s, B, D):
    """Renormalised only when the sum is "nearly 1 anyway" (within 0.1)."""
    if abs(s.weights[:s.mu].sum() - 1) < 0.1:
        return _weights_renormalised(mean, sigma, p_sigma, Y_sorted, s, B, D)
    return mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B, D)


def _sigma_at_0_7(mean, sigma, p_sigma, Y_sorted, s, B, D):
    return mean_and_path(mean, 0.7, p_sigma, Y_sorted, s, B, D)     # the σ of a first test


def _squeezed(mean, sigma, p_sigma, Y_sorted, s, B, D):
    y_w = np.squeeze(s.weights[:s.mu] @ Y_sorted[:s.mu])            # n = 1: 0-d
    C_inv_half = np.squeeze(B @ np.diag(1 / D) @ B.T)
    coefficient = math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff)
    return mean + s.c_m * sigma * y_w, (1 - s.c_sigma) * p_sigma + coefficient * C_inv_half @ y_w


def _kept_by_identity(function):
    """``function``, its results kept by the identity of its arguments (held, so that no id is
    reused; numbers by value): stale once the caller changes an array in place and calls again."""
    kept = {}

    def answer(*args, **kwargs):
        key = (*(a if type(a) in (int, float) else id(a) for a in args),
               *sorted(kwargs.items()))
        if key not in kept:
            kept[key] = (args, function(*args, **kwargs))
        return kept[key][1]
    return answer


SOLUTION = (mean_and_path,)

RIGHT = {
    "C rebuilt as B D² Bᵀ, C^{-1/2} from np.linalg.eigh": (_through_C,),
    "a loop over the positive weights, the path's step in the eigenbasis":
        (_positive_weights_loop,),
}

WRONG = {
    "c_m dropped": (lambda *a: _mean_and_path(*a, c_m=1.0),),
    "all λ weights recombined (the negative ones too)":
        (lambda *a: _mean_and_path(*a, weights_upto=len(a[3])),),
    "c_σ recomputed as [H16]'s default (μ_eff + 2)/(n + μ_eff + 5), not s.c_sigma":
        (_c_sigma_recomputed,),
    "μ taken as λ // 2, not s.mu": (lambda *a: _mean_and_path(*a, weights_upto=len(a[3]) // 2),),
    "C^{-1/2} as B diag(1/D²) Bᵀ (C^{-1})": (lambda *a: _mean_and_path(*a, inv=lambda D: 1 / D ** 2),),
    "C^{-1/2} as B diag(D) Bᵀ (C^{1/2})": (lambda *a: _mean_and_path(*a, inv=lambda D: D),),
    "sqrt(μ_eff) forgotten": (lambda *a: _mean_and_path(*a, mu_eff=1.0),),
    "the path not decayed by 1 − c_σ": (lambda *a: _mean_and_path(*a, decay=False),),
    "σ forgotten in the mean's step":
        (lambda m, sigma, *rest: (_mean_and_path(m, 1.0, *rest)[0],
                                  _mean_and_path(m, sigma, *rest)[1]),),
    "p_σ updated in place": (_path_decayed_in_place,),
    "the path from the mean's shift c_m ⟨y⟩_w, not ⟨y⟩_w": (_path_from_the_mean_shift,),
    "C^{-1/2} as Bᵀ diag(1/D) B (eigenvectors taken as rows)": (_eigenvectors_as_rows,),
    "C^{-1/2} without the rotation back (diag(1/D) Bᵀ)": (_not_rotated_back,),
    "the first μ weights renormalised to sum to 1": (_weights_renormalised,),
    "the first μ weights renormalised when their sum is within 0.1 of 1":
        (_renormalised_near_one,),
    "σ taken as 0.7 whatever the sigma given": (_sigma_at_0_7,),
    "⟨y⟩_w and C^-1/2 squeezed (n = 1: 0-d, matmul fails)": (_squeezed,),
    'the result kept by the identity of its inputs':
        (_kept_by_identity(mean_and_path),),
}
