"""The check of ex14: [H16] eqs. 45–47 and h_σ written out term by term; a C that differs is
told which of its three terms (decay, rank-one, rank-μ) is off; the inputs left as they were;
s.chi_n the exact E‖N(0, I)‖, and in one case sqrt(n − ½), neither it nor [H16]'s approximation."""

import math
from types import SimpleNamespace

import numpy as np

from checking import assert_close, call_keeping_inputs

NAME = "CMA-ES covariance update"
FUNCTIONS = ("covariance_update",)
SEED = 14


def exact_chi(n):
    """E‖N(0, I)‖ = sqrt(2) Γ((n + 1)/2) / Γ(n/2), the chi distribution's mean (the package
    stores [H16]'s approximation sqrt(n) (1 − 1/(4n) + 1/(21n²)))."""
    return math.sqrt(2) * math.exp(math.lgamma((n + 1) / 2) - math.lgamma(n / 2))


def approximate_chi(n):
    """[H16]'s approximation of E‖N(0, I)‖ (p. 28), which ``mini_drlcma.cmaes`` stores."""
    return math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))


def half_chi(n):
    """sqrt(n − ½), another approximation of E‖N(0, I)‖: neither the exact value nor [H16]'s."""
    return math.sqrt(n - 0.5)


# the FAIL line's words for s.chi_n
CHI_WORDS = {exact_chi: "the exact E‖N(0, I)‖", half_chi: "sqrt(n − ½), another approximation"}

# (n, λ, g, ‖p_σ‖ / E‖N(0, I)‖[, s.chi_n]): at g = 1 the path is short but h_σ = 0 only through
# the 1/sqrt(1 − (1 − c_σ)^(2g)) correction; then h_σ = 1, a long path (h_σ = 0), h_σ = 1;
# then close to the threshold 1.4 + 2/(n+1) on both sides: at g = 2 just below it (h_σ = 1;
# a correction with ^g or without its root puts it above), at g = 50 just above it (h_σ = 0;
# below 1.4 + 2/n, and below the threshold with sqrt(n) for E‖N(0, I)‖); at g = 100 (the
# correction exactly 1), 4e-4 above it: s.chi_n is the exact E‖N(0, I)‖ (h_σ = 0), [H16]'s
# approximation of it 8e-4 larger (with it h_σ would be 1); None:
# ‖p_σ‖ exactly on the threshold (g = 100: the correction is exactly 1), where h_σ = 0 (n = 3
# and n = 2 keep the tie through the usual ways of writing the test: squared, split, ...);
# s.chi_n = sqrt(n − ½), 2.3 % below the exact E‖N(0, I)‖, and a path 1.6e-3 above the
# threshold (h_σ = 0; below it with E‖N(0, I)‖ recomputed, exactly or by [H16]'s approximation)
CASES = ((4, 8, 1, 1.5), (3, 7, 30, 0.8), (5, 9, 3, 4.0), (2, 6, 50, 1.9), (4, 8, 2, 1.45),
         (2, 6, 50, 2.2), (2, 6, 100, 2.0675), (3, 7, 100, None), (2, 6, 100, 2.07, half_chi),
         (1, 4, 10, 0.7),                                # n = 1: p_c (1,), C (1, 1)
         (3, 8, 4, 0.8, exact_chi, 3))                   # μ = s.mu = 3 ≠ λ // 2, h_σ = 1
# (n, λ, g, ε, μ): ‖p_σ‖ a factor 1 + ε above the threshold once divided by the correction
# at g (h_σ = 0): at g = 5 the correction is 0.986, at g = 30 1 − 2.5e-10 (not 1: the
# correction holds at every g, and its exponent is 2g, not 2^g); μ ≠ λ // 2 (read s.mu)
NEAR = ((4, 8, 5, 1e-3, 3), (3, 7, 30, 1e-11, 2))


def strategy(n, lam, chi=exact_chi, mu=None):
    """Constants of the shape of [H16]'s (weights eq. 49/53), rates chosen so each term shows;
    with a chosen μ, the weights ln(μ + ½) − ln i (eq. 49's at μ = λ/2)."""
    top = math.log((lam + 1) / 2) if mu is None else math.log(mu + 0.5)
    mu = lam // 2 if mu is None else mu
    w_prime = top - np.log(np.arange(1, lam + 1))
    negative = w_prime < 0
    weights = np.where(negative, 0.6 * w_prime / -w_prime[negative].sum(),
                       w_prime / w_prime[:mu].sum())       # Σ w_j = 1 − 0.6 ≠ 0
    mu_eff = weights[:mu].sum() ** 2 / (weights[:mu] ** 2).sum()
    return SimpleNamespace(weights=weights, mu=mu, mu_eff=mu_eff, c_c=0.35, c_1=0.08,
                           c_mu=0.15, c_sigma=0.3, chi_n=chi(n))


def h_sigma_off(h_sigma, args, what, chi) -> str:
    """The FAIL line of an h_σ that differs; it names s.chi_n (here ``chi(n)``) when E‖N(0, I)‖
    recomputed in its place, exactly or by [H16]'s approximation, gives the answer's h_σ (off
    the threshold: on it, < for ≤ gives the same)."""
    expected = reference(*args)[2]
    n, s = len(args[3]), args[-1]
    for name, other in (("the exact E‖N(0, I)‖", exact_chi),
                        ("[H16]'s approximation", approximate_chi)):
        recomputed = SimpleNamespace(**{**vars(s), "chi_n": other(n)})
        if (other is not chi and "on the threshold" not in what and "a factor 1 +" not in what
                and reference(*args[:-1], recomputed)[2] == h_sigma):
            return (f"h_sigma {what}: {h_sigma}, expected {expected}: s.chi_n = {s.chi_n:.6g} "
                    f"({CHI_WORDS[chi]} here), not {name} {other(n):.6g}: read s.chi_n, "
                    "do not recompute it")
    return f"h_sigma {what}: {h_sigma}, expected {expected}"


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


TERMS = {"decay": "the decay (1 + c₁ δ(h_σ) − c₁ − c_μ Σ_j w_j) C",
         "c_1": "the rank-one term c₁ p_c p_cᵀ",
         "c_mu": "the rank-μ term c_μ Σ_i w°_i y_i y_iᵀ"}


def term_off(covariance_update, args, new_C, expected_C):
    """Which term of eq. 47 a C that differs has wrong: the decay if the difference is a
    multiple of C; the rank-one (rank-μ) term if the answer agrees once c₁ (c_μ) is 0; ""
    if none of these tells."""
    C, s = args[0], args[-1]
    diff = new_C - expected_C
    factor = np.sum(diff * C) / np.sum(C * C)
    if np.linalg.norm(diff - factor * C) <= 1e-7 * np.linalg.norm(diff):
        return TERMS["decay"]
    for rate in ("c_1", "c_mu"):
        without = (*args[:-1], SimpleNamespace(**{**vars(s), rate: 0.0}))
        mine = covariance_update(*[a.copy() if isinstance(a, np.ndarray) else a for a in without])
        if np.allclose(mine[1], reference(*without)[1], rtol=1e-9, atol=1e-12):
            return TERMS[rate]
    return ""


def path(rng, n, length, s):
    """p_σ of ‖p_σ‖ = length · E‖N(0, I)‖ in a random direction; length None: along the
    first axis, exactly (1.4 + 2/(n+1)) E‖N(0, I)‖ long."""
    if length is None:
        return np.r_[(1.4 + 2 / (n + 1)) * s.chi_n, np.zeros(n - 1)]
    p_sigma = rng.standard_normal(n)
    return p_sigma * (length * s.chi_n / np.linalg.norm(p_sigma))


def corrected(n, g, epsilon, s):
    """‖p_σ‖ / E‖N(0, I)‖ that puts ‖p_σ‖ / sqrt(1 − (1 − c_σ)^(2g)) a factor 1 + ε above the
    threshold."""
    return (1.4 + 2 / (n + 1)) * math.sqrt(1 - (1 - s.c_sigma) ** (2 * g)) * (1 + epsilon)


def compare(covariance_update, seed=SEED, cases=CASES, near=NEAR):
    rng = np.random.default_rng(seed)
    near_cases = [(n, lam, g, ("ε", epsilon), exact_chi, mu) for n, lam, g, epsilon, mu in near]
    for i, (n, lam, g, length, *chi_mu) in enumerate((*cases, *near_cases)):
        chi, mu = (list(chi_mu) + [exact_chi, None][len(chi_mu):])[:2]      # the defaults
        s = strategy(n, lam, chi, mu)
        length, epsilon = (corrected(n, g, length[1], s), length[1]) if isinstance(length, tuple) \
            else (length, None)
        B = np.linalg.qr(rng.standard_normal((n, n)))[0]
        D = rng.uniform(0.4, 2.0, n)
        if i == 0:                                          # the task's ends: 0.01 and 10
            D[:2] = 0.01, 10.0
        C = B @ np.diag(D ** 2) @ B.T
        p_c, Y = rng.standard_normal(n), rng.standard_normal((lam, n)) * D
        if i == 0:          # the worst step 1e-150 long: ‖C^-1/2 y‖² ~ 1e-300 in w°, no floor
            Y[-1] *= 1e-150
        p_sigma = path(rng, n, length, s)
        args = (C, B, D, p_c, Y, p_sigma, g, s)
        new_p_c, new_C, h_sigma = call_keeping_inputs(covariance_update, args,
                                                      "C B D p_c Y_sorted p_sigma generation s")
        expected = reference(*args)
        what = (f"(n = {n}, g = {g}, ‖p_σ‖ = {length} E‖N(0, I)‖)" if length is not None else
                f"(n = {n}, g = {g}, ‖p_σ‖ exactly on the threshold: the test is strict)")
        if mu is not None:
            what = what[:-1] + f", μ = s.mu = {mu}, not λ // 2 = {lam // 2})"
        if epsilon:
            what = (f"(n = {n}, g = {g}, ‖p_σ‖ / sqrt(1 − (1 − c_σ)^(2g)) a factor 1 + {epsilon:g} "
                    f"above the threshold: the correction at every g, its exponent 2g; μ = s.mu "
                    f"= {mu}, not λ // 2 = {lam // 2})")
        assert not isinstance(h_sigma, (bool, np.bool_)), \
            f"h_sigma is a {type(h_sigma).__name__}: return the number 0 or 1 (−h and h + h are " \
            "not a bool's)"
        assert h_sigma == expected[2], h_sigma_off(h_sigma, args, what, chi)
        assert_close(new_p_c, expected[0], f"p_c {what}")
        if not np.allclose(new_C, expected[1], rtol=1e-9, atol=1e-12):
            term = term_off(covariance_update, args, np.asarray(new_C), expected[1])
            assert_close(new_C, expected[1], f"C {what}: {term}" if term else f"C {what}")
