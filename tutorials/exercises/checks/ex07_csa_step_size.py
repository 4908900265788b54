"""The check of ex07: [H16] eq. 44 with purecma's cap, on paths of every length, with d_σ > c_σ
(as [H16]'s defaults) and with c_σ > d_σ (where the exponent goes below −1, to −300, −710 and
−740: compared relatively, to within two spacings of the smallest float, 1e-323); s.chi_n is
the exact E‖N(0, I)‖, not the approximation the package stores, then sqrt(n − ½), neither of
them."""

import itertools
import math
from types import SimpleNamespace

import numpy as np

from checking import assert_allclose, call_keeping_inputs

NAME = "CSA step-size update"
FUNCTIONS = ("csa_step_size",)
SEED = 6
CASES = (2, 5, 12)                              # n
# short paths (σ shrinks), about E‖N(0, I)‖, long ones (σ grows), very long (capped), and
# either side of the cap: the exponent is 1 at 1 + d_σ / c_σ = 4.25
LENGTHS = (0.2, 1.0, 1.8, 12.0, 40.0, 4.0, 4.5)  # ‖p_σ‖ / E‖N(0, I)‖
# (c_σ, d_σ): d_σ > c_σ, as [H16]'s defaults have it, and c_σ > d_σ, where a short path's
# exponent goes below −1, to −300 at c_σ / d_σ = 375, to −710 at 887.5, where σ is subnormal,
# and to −740 at 925, where σ is a few hundred times the smallest float (the rule caps it above
# only; compared to within two spacings of it, 1e-323); no exponent above 700 (where e^x
# overflows: capping the factor e^x at e is right too)
CONSTANTS = ((0.4, 1.3), (0.9, 0.5), (0.9, 0.0024), (0.71, 0.0008), (0.74, 0.0008))


def exact_chi(n):
    """E‖N(0, I)‖ = sqrt(2) Γ((n + 1)/2) / Γ(n/2), the chi distribution's mean."""
    return math.sqrt(2) * math.exp(math.lgamma((n + 1) / 2) - math.lgamma(n / 2))


def approximate_chi(n):
    """[H16]'s approximation of E‖N(0, I)‖ (p. 28), which ``mini_drlcma.cmaes`` stores."""
    return math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))


def half_chi(n):
    """sqrt(n − ½), another approximation of E‖N(0, I)‖: neither the exact value nor [H16]'s."""
    return math.sqrt(n - 0.5)


# s.chi_n of the cases, and the FAIL line's words for it
CHI_N = ((exact_chi, "the exact value"), (half_chi, "sqrt(n − ½), another approximation"))


def reference(sigma, p_sigma, s):
    """[H16 eq. 44] with purecma's cap, the norm summed out by hand."""
    length = math.sqrt(sum(p * p for p in p_sigma))
    exponent = (s.c_sigma / s.d_sigma) * (length / s.chi_n - 1)
    return sigma * math.exp(exponent if exponent < 1 else 1.0)


def recomputed_chi(mine, sigma, p_sigma, s) -> str:
    """The words for E‖N(0, I)‖ recomputed (exactly, or by [H16]'s approximation) if
    ``mine`` is off and is the rule with that value in place of s.chi_n; "" if not."""
    n = len(p_sigma)
    for name, chi in (("the exact value", exact_chi(n)),
                      ("[H16]'s approximation", approximate_chi(n))):
        recomputed = SimpleNamespace(**{**vars(s), "chi_n": chi})
        try:
            if (np.isclose(mine, reference(sigma, p_sigma, recomputed), rtol=1e-9)
                    and not np.isclose(mine, reference(sigma, p_sigma, s), rtol=1e-9)):
                return f"{name} {chi:.6g}"
        except (TypeError, ValueError):
            return ""
    return ""


def exponent(length, s) -> str:
    """The FAIL line's words for the exponent of eq. 44 at this path length, and its cap."""
    value = s.c_sigma / s.d_sigma * (length - 1)
    if value > 1:
        return f"so the exponent {value:.4g} is capped at 1"
    return f"the exponent {value:.4g}, under the cap of 1" + \
        (" and below −1: there is no lower cap" if value < -1 else "")


def compare(csa_step_size, seed=SEED, cases=CASES, lengths=LENGTHS, constants=CONSTANTS):
    rng = np.random.default_rng(seed)
    for (chi, chi_words), (c_sigma, d_sigma) in itertools.product(CHI_N, constants):
        which = f"c_σ = {c_sigma} > d_σ = {d_sigma}, " if c_sigma > d_sigma else ""
        for n in cases:
            s = SimpleNamespace(c_sigma=c_sigma, d_sigma=d_sigma, chi_n=chi(n))
            for length in lengths:
                if c_sigma / d_sigma * (length - 1) > 700:      # e^x overflows: capping the
                    continue                                    # factor at e is right too
                p_sigma = rng.standard_normal(n)
                p_sigma *= length * s.chi_n / np.linalg.norm(p_sigma)
                sigma = rng.uniform(0.1, 2.0)
                mine = call_keeping_inputs(csa_step_size, (sigma, p_sigma, s), "sigma p_sigma s")
                recomputed = recomputed_chi(mine, sigma, p_sigma, s)
                if recomputed:
                    raise AssertionError(
                        f"sigma (n = {n}, ‖p_σ‖ = {length} E‖N(0, I)‖) is σ with {recomputed} of "
                        f"E‖N(0, I)‖, not s.chi_n = {s.chi_n:.6g} ({chi_words} here): read "
                        "s.chi_n, do not recompute it")
                assert_allclose(mine, reference(sigma, p_sigma, s), 1e-9, 1e-323,  # σ e^−740 too
                                f"sigma (n = {n}, {which}‖p_σ‖ = {length} E‖N(0, I)‖, "
                                f"{exponent(length, s)})")
    far_sigmas(csa_step_size, rng)


def far_sigmas(csa_step_size, rng):
    """σ of 1e-300, 1e300 and 6e307 (× e: 1.6e308), on a short path and a capped long one: the
    rule has no floor and no cap on σ itself."""
    s = SimpleNamespace(c_sigma=0.4, d_sigma=1.3, chi_n=exact_chi(4))
    for sigma in (1e-300, 1e300, 6e307):
        for length in (0.2, 40.0):
            p_sigma = rng.standard_normal(4)
            p_sigma *= length * s.chi_n / np.linalg.norm(p_sigma)
            mine = call_keeping_inputs(csa_step_size, (sigma, p_sigma, s), "sigma p_sigma s")
            assert_allclose(mine, reference(sigma, p_sigma, s), 1e-9, 0.0,
                            f"sigma (σ = {sigma:g}, ‖p_σ‖ = {length} E‖N(0, I)‖, "
                            f"{exponent(length, s)}: no floor and no cap on σ itself)")
