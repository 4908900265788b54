"""ex14: [H16] eqs. 45–47 with h_σ and the active (negative-weight) rank-μ update."""

import math

import numpy as np


def _update(C, B, D, p_c, Y, p_sigma, g, s, *, correct=True, stall=True, delta_h=True,
            w_circ=True, sum_w=True, mu_eff=True, new_path=True, all_lambda=True,
            power=2, root=True, offset=1, chi=lambda n, s: s.chi_n, strict=True, plain_norm=False,
            delta_sign=1, correction_at=None, mu=lambda s, lam: s.mu, floor=0.0):
    n = p_c.size
    y_w = s.weights[:mu(s, len(Y))] @ Y[:mu(s, len(Y))]                        # eq. 41
    correction = 1 - (1 - s.c_sigma) ** (power * g)
    correction = math.sqrt(correction) if root else correction
    if correction_at:                                       # another correction, (c_σ, g) → it
        correction = correction_at(s.c_sigma, g)
    norm = np.linalg.norm(p_sigma) / (correction if correct else 1)
    threshold = (1.4 + 2 / (n + offset)) * chi(n, s)
    h_sigma = int(norm < threshold if strict else norm <= threshold)             # p. 28
    h = h_sigma if stall else 1
    new_p_c = (1 - s.c_c) * p_c + h * math.sqrt(
        s.c_c * (2 - s.c_c) * (s.mu_eff if mu_eff else 1.0)) * y_w             # eq. 45
    Z = (Y @ B) / D                                                            # D⁻¹ Bᵀ y_i, rows
    mahalanobis_sq = np.maximum(np.sum(Z * Z, axis=1), floor)                  # ‖C^{-1/2} y_i‖²
    if plain_norm:
        mahalanobis_sq = np.sum(Y * Y, axis=1)
    w = s.weights.copy()
    if w_circ:
        w = np.where(w >= 0, w, w * n / mahalanobis_sq)                        # eq. 46
    if not all_lambda:
        w[s.mu:] = 0.0
    dh = delta_sign * (1 - h_sigma) * s.c_c * (2 - s.c_c) if delta_h else 0.0
    decay = 1 + s.c_1 * dh - s.c_1 - s.c_mu * (s.weights.sum() if sum_w else 1.0)
    rank_one = np.outer(new_p_c, new_p_c) if new_path else np.outer(p_c, p_c)
    new_C = decay * C + s.c_1 * rank_one + s.c_mu * (Y.T * w) @ Y              # eq. 47
    return new_p_c, new_C, h_sigma


def covariance_update(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    return _update(C, B, D, p_c, Y_sorted, p_sigma, generation, s)


def _updated_in_place(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    new_p_c, new_C, h_sigma = covariance_update(C, B, D, p_c, Y_sorted, p_sigma, generation, s)
    p_c[...], C[...] = new_p_c, new_C                  # the caller's arrays
    return p_c, C, h_sigma


def _variant(**how):
    return lambda *args: _update(*args, **how)


def _loops_and_solve(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    """Loops; h_σ by the squared lengths; yᵀ C⁻¹ y by a linear solve; c₁ δ(h_σ) C apart."""
    n, lam = len(p_c), len(Y_sorted)
    y_w = np.zeros(n)
    for i in range(s.mu):
        y_w += s.weights[i] * Y_sorted[i]
    bound = (1.4 + 2 / (n + 1)) ** 2 * s.chi_n ** 2 * (1 - (1 - s.c_sigma) ** (2 * generation))
    h_sigma = 1 if p_sigma @ p_sigma < bound else 0
    new_p_c = (1 - s.c_c) * p_c + h_sigma * np.sqrt(s.c_c * (2 - s.c_c) * s.mu_eff) * y_w
    new_C = (1 - s.c_1 - s.c_mu * np.sum(s.weights)) * C + s.c_1 * np.outer(new_p_c, new_p_c)
    for i in range(lam):
        w = s.weights[i]
        if w < 0:
            w *= n / (Y_sorted[i] @ np.linalg.solve(C, Y_sorted[i]))
        new_C += s.c_mu * w * np.outer(Y_sorted[i], Y_sorted[i])
    new_C += s.c_1 * (1 - h_sigma) * s.c_c * (2 - s.c_c) * C
    return new_p_c, new_C, h_sigma


def _einsum_and_where(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    """C^{-1/2} built from B and D, w° by np.where, the rank-μ sum by einsum."""
    n = len(p_c)
    w = np.asarray(s.weights, dtype=float)
    y_w = w[:s.mu] @ Y_sorted[:s.mu]
    corrected = np.linalg.norm(p_sigma) / np.sqrt(1 - (1 - s.c_sigma) ** (2 * generation))
    h_sigma = int(corrected < (1.4 + 2 / (n + 1)) * s.chi_n)
    new_p_c = (1 - s.c_c) * p_c + h_sigma * np.sqrt(s.c_c * (2 - s.c_c) * s.mu_eff) * y_w
    whitened = Y_sorted @ (B @ np.diag(1 / D) @ B.T)                           # rows C^{-1/2} y_i
    w_circ = np.where(w >= 0, w, w * n / np.einsum("ij,ij->i", whitened, whitened))
    decay = 1 + s.c_1 * (1 - h_sigma) * s.c_c * (2 - s.c_c) - s.c_1 - s.c_mu * w.sum()
    rank_mu = np.einsum("i,ij,ik->jk", w_circ, Y_sorted, Y_sorted)
    return new_p_c, decay * C + s.c_1 * np.outer(new_p_c, new_p_c) + s.c_mu * rank_mu, h_sigma


def _squeezed(C, B, D, p_c, Y_sorted, p_sigma, generation, s):
    new_p_c, new_C, h_sigma = covariance_update(C, B, D, p_c, Y_sorted, p_sigma, generation, s)
    return np.squeeze(new_p_c), np.squeeze(new_C), h_sigma          # n = 1: 0-d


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


SOLUTION = (covariance_update,)

RIGHT = {
    "loops; h_σ on squared lengths; yᵀC⁻¹y by np.linalg.solve; c₁δ(h_σ)C added apart":
        (_loops_and_solve,),
    "C^{-1/2} from B and D, w° by np.where, the rank-μ sum by einsum": (_einsum_and_where,),
}

# the term of C each mistake of C's own is in: the check's FAIL line names it
TERM_OF = {"δ(h_σ) left out of the decay": "decay", "decay 1 − c₁ − c_μ (Σ w_j taken as 1)": "decay",
           "c₁ δ(h_σ) subtracted in the decay": "decay",
           "negative weights used as they are (no w°)": "rank-μ",
           "rank-μ over the μ best only": "rank-μ", "w° with ‖y_i‖², not ‖C^{-1/2} y_i‖²": "rank-μ",
           "rank-one term with the old p_c": "rank-one"}

WRONG = {
    "h_σ returned as a NumPy bool": (lambda *args: (lambda p_c, C, h: (p_c, C, np.bool_(h)))(
        *covariance_update(*args)),),
    "h_σ without the 1/sqrt(1 − (1 − c_σ)^(2g)) correction": (_variant(correct=False),),
    "h_σ left out of the p_c update": (_variant(stall=False),),
    "δ(h_σ) left out of the decay": (_variant(delta_h=False),),
    "negative weights used as they are (no w°)": (_variant(w_circ=False),),
    "decay 1 − c₁ − c_μ (Σ w_j taken as 1)": (_variant(sum_w=False),),
    "sqrt(μ_eff) forgotten in p_c": (_variant(mu_eff=False),),
    "rank-one term with the old p_c": (_variant(new_path=False),),
    "rank-μ over the μ best only": (_variant(all_lambda=False),),
    "h_σ correction (1 − c_σ)^g, not ^(2g)": (_variant(power=1),),
    "h_σ correction without its square root": (_variant(root=False),),
    "h_σ threshold 1.4 + 2/n": (_variant(offset=0),),
    "h_σ threshold with sqrt(n) for E‖N(0, I)‖": (_variant(chi=lambda n, s: math.sqrt(n)),),
    "h_σ threshold with E‖N(0, I)‖ recomputed by [H16]'s approximation, s.chi_n not read": (
        _variant(chi=lambda n, s: math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))),),
    "h_σ threshold with E‖N(0, I)‖ recomputed exactly (from Γ), s.chi_n not read": (
        _variant(chi=lambda n, s: math.sqrt(2) * math.exp(math.lgamma((n + 1) / 2)
                                                           - math.lgamma(n / 2))),),
    "h_σ = 1 also on the threshold (≤ instead of <)": (_variant(strict=False),),
    "w° with ‖y_i‖², not ‖C^{-1/2} y_i‖²": (_variant(plain_norm=True),),
    "c₁ δ(h_σ) subtracted in the decay": (_variant(delta_sign=-1),),
    "the caller's C and p_c updated in place (and returned)": (_updated_in_place,),
    "h_σ's correction written (1 − c_σ) ** 2 ** g, that is (1 − c_σ)^(2^g)":
        (_variant(correction_at=lambda c, g: math.sqrt(1 - (1 - c) ** 2 ** g)),),
    "h_σ's correction dropped after generation 20":
        (_variant(correction_at=lambda c, g: 1.0 if g > 20 else
                  math.sqrt(1 - (1 - c) ** (2 * g))),),
    "μ taken as λ // 2, not s.mu": (_variant(mu=lambda s, lam: lam // 2),),
    "p_c and C squeezed (n = 1: 0-d)": (_squeezed,),
    'the result kept by the identity of its inputs':
        (_kept_by_identity(covariance_update),),
    '‖C^-1/2 y_i‖² floored at 1e-8 in w°':
        (_variant(floor=1e-8),),
    '‖C^-1/2 y_i‖² floored at 1e-12 in w°':
        (_variant(floor=1e-12),),
}
