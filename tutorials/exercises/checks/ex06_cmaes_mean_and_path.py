"""The check of ex06: [H16] eqs. 41–43 written out term by term, also with μ ≠ λ // 2 and with
a c_σ that is not [H16]'s default, with positive weights that do not sum to 1, the inputs left
as they were."""

import math
from types import SimpleNamespace

import numpy as np

from checking import assert_close, call_keeping_inputs

NAME = "CMA-ES mean and evolution path"
FUNCTIONS = ("mean_and_path",)
SEED = 5
CASES = ((6, 9, 0.7), (3, 6, 1.5), (10, 10, 1.0), (3, 8, 0.8, 3),   # (n, λ, c_m[, μ[, c_σ
         (4, 8, 1.2, 4, 0.3), (5, 8, 0.9, 4, None, 0.8),            # [, Σ of the positive w]]])
         (4, 8, 1.1, 4, None, 0.95), (3, 7, 0.9, 3, None, 1 - 1e-7),
         (1, 4, 0.8))                                               # n = 1: still (n,) arrays
SIGMAS = (0.7, 0.3, 1.9)                        # σ of case i: SIGMAS[i % 3]
WIDE = 2                        # case 2's axes from 0.01 to 10 long (C's condition 1e6)


def default_c_sigma(n, mu_eff):
    """[H16]'s default c_σ = (μ_eff + 2) / (n + μ_eff + 5) (eq. 55)."""
    return (mu_eff + 2) / (n + mu_eff + 5)


def strategy(lam, n, c_m, mu=None, c_sigma=None, positive_sum=1.0):
    """Constants shaped like [H16]'s defaults (eqs. 49, 53, 55), with a chosen c_m; with a
    chosen μ, the weights ln(μ + ½) − ln i (eq. 49's at μ = λ/2); with a chosen c_σ, that;
    the positive weights summing to ``positive_sum`` (eq. 53's 1 by default; μ_eff is the
    same for any sum)."""
    top = math.log((lam + 1) / 2) if mu is None else math.log(mu + 0.5)
    mu = lam // 2 if mu is None else mu
    w_prime = top - np.log(np.arange(1, lam + 1))
    weights = np.where(w_prime >= 0, positive_sum * w_prime / w_prime[:mu].sum(), 0.3 * w_prime)
    mu_eff = weights[:mu].sum() ** 2 / (weights[:mu] ** 2).sum()
    return SimpleNamespace(weights=weights, mu=mu, c_m=c_m, mu_eff=mu_eff,
                           c_sigma=default_c_sigma(n, mu_eff) if c_sigma is None else c_sigma)


def reference(mean, sigma, p_sigma, Y_sorted, s, B, D):
    """The three equations, term by term: the new mean and the new path, each as (what it
    keeps of the old one, what it adds)."""
    y_w = np.zeros(len(mean))
    for i in range(s.mu):                                       # [H16 eq. 41]
        y_w += s.weights[i] * Y_sorted[i]
    mean_step = s.c_m * sigma * y_w                             # [H16 eq. 42]
    C_inv_half = B @ np.diag(1 / D) @ B.T
    path_step = math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff) * (C_inv_half @ y_w)  # eq. 43
    return (mean, mean_step), ((1 - s.c_sigma) * p_sigma, path_step)


def what_differs(mine, kept, added, name) -> str:
    """What the FAIL line says of ``mine`` against ``kept + added``: the added term off by a
    factor, or pointing elsewhere."""
    if np.shape(mine) != np.shape(added):
        return ""
    mine_added = np.asarray(mine, dtype=float) - kept
    factor = float(np.vdot(mine_added, added) / np.vdot(added, added))
    if np.allclose(mine_added, factor * added, rtol=1e-9, atol=1e-12):
        return f"; its added term is {factor:.4g} × {name}"
    return f"; its added term is not along {name}"


def compare(mean_and_path, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for i, (n, lam, c_m, *mu_c_sigma) in enumerate(cases):
        s = strategy(lam, n, c_m, *mu_c_sigma)
        B = np.linalg.qr(rng.standard_normal((n, n)))[0]    # a rotation, not I
        D = rng.uniform(0.3, 2.0, n)                        # axes of different lengths
        if i == WIDE:                                       # from 0.01 to 10, the task's ends
            D = np.r_[0.01, 10.0, 10 ** rng.uniform(-2, 1, n - 2)]
        mean, p_sigma = rng.standard_normal(n), rng.standard_normal(n)
        Y_sorted = rng.standard_normal((lam, n))
        args = (mean, SIGMAS[i % 3], p_sigma, Y_sorted, s, B, D)
        new_mean, new_path = call_keeping_inputs(mean_and_path, args,
                                                 "mean sigma p_sigma Y_sorted s B D")
        (old_mean, mean_step), (decayed, path_step) = reference(*args)
        case = f"n = {n}, c_m = {c_m}, σ = {SIGMAS[i % 3]}" + ("" if s.mu == lam // 2 else
                                          f", μ = s.mu = {s.mu}, not λ // 2 = {lam // 2}")
        if s.c_sigma != default_c_sigma(n, s.mu_eff):
            case += f", c_σ = s.c_sigma = {s.c_sigma:g}, not [H16]'s default " \
                f"(μ_eff + 2)/(n + μ_eff + 5) = {default_c_sigma(n, s.mu_eff):.4g}"
        if abs(s.weights[:s.mu].sum() - 1) > 1e-12:
            case += f", the first μ weights summing to {s.weights[:s.mu].sum():.9g}: use them " \
                "as they are, do not renormalise"
        assert_close(new_mean, old_mean + mean_step,
                     f"mean ({case}{what_differs(new_mean, old_mean, mean_step, 'c_m σ ⟨y⟩_w')})")
        if np.shape(new_path) == np.shape(p_sigma) and \
                np.allclose(new_path, p_sigma + path_step, rtol=1e-9, atol=1e-12):
            raise AssertionError(f"p_sigma ({case}): p_σ is not decayed by 1 − c_σ")
        assert_close(new_path, decayed + path_step, f"p_sigma ({case}" + what_differs(
            new_path, decayed, path_step, "sqrt(c_σ (2 − c_σ) μ_eff) C^-1/2 ⟨y⟩_w") + ")")
