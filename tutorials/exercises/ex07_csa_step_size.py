"""Exercise 7 — CMA-ES: cumulative step-size adaptation (CSA).

Task: return the new step size

    σ ← σ · exp( min(1, (c_σ / d_σ) · (‖p_σ‖ / E‖N(0, I)‖ − 1)) )   [H16 eq. 44]

given the *updated* path p_σ (n,) and the strategy constants ``s``
(s.c_sigma, s.d_sigma, s.chi_n = E‖N(0, I)‖). [H16] eq. 44 has no ``min``:
the cap at 1 (σ grows by at most a factor e per generation) is Hansen's
``purecma`` safeguard, which ``mini_drlcma.cmaes`` uses too, and the check
gives paths long enough to reach it. Why does a long path mean "take bigger
steps"?

Run ``python ex07_csa_step_size.py`` to check against the rule written out in
``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import math
import sys
from types import SimpleNamespace

import numpy as np

from checking import assert_close, run_check


def csa_step_size(sigma, p_sigma, s):
    # ---- your code here ----
    raise NotImplementedError


def reference(sigma, p_sigma, s):
    """[H16 eq. 44] with purecma's cap, the norm summed out by hand."""
    length = math.sqrt(sum(p * p for p in p_sigma))
    exponent = (s.c_sigma / s.d_sigma) * (length / s.chi_n - 1)
    return sigma * math.exp(exponent if exponent < 1 else 1.0)


def check(fn=csa_step_size) -> bool:
    def compare():
        rng = np.random.default_rng(6)
        for n in (2, 5, 12):
            s = SimpleNamespace(c_sigma=0.4, d_sigma=1.3,
                                chi_n=math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n)))
            # short paths (σ shrinks), about E‖N(0, I)‖, long ones (σ grows), very long (capped)
            for length in (0.2, 1.0, 1.8, 12.0, 40.0):
                p_sigma = rng.standard_normal(n)
                p_sigma *= length * s.chi_n / np.linalg.norm(p_sigma)
                sigma = rng.uniform(0.1, 2.0)
                assert_close(fn(sigma, p_sigma, s), reference(sigma, p_sigma, s),
                             f"sigma (n = {n}, ‖p_σ‖ = {length} E‖N(0, I)‖)")
    return run_check("CSA step-size update", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
