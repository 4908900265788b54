"""Exercise 7 — CMA-ES: cumulative step-size adaptation (CSA).

Task: return the new step size

    σ ← σ · exp( min(1, (c_σ / d_σ) · (‖p_σ‖ / E‖N(0, I)‖ − 1)) )   [H16 eq. 44]

given the *updated* path p_σ (n,) and the strategy constants ``s``
(s.c_sigma, s.d_sigma, s.chi_n = E‖N(0, I)‖: read it, do not recompute it;
the package stores [H16]'s approximation, the check gives the exact value,
then another approximation, sqrt(n − ½)). [H16] eq. 44 has no ``min``: the
cap at 1 (σ grows by at most a factor e per generation) is Hansen's
``purecma`` safeguard, which ``mini_drlcma.cmaes`` uses too, and the check
gives paths long enough to reach it. The cap is above only: the check also
gives constants with c_σ > d_σ, where a short path's exponent is below −1
(down to −740, where σ is subnormal: no lower cap of any size), and no
exponent above 700 (where e^x overflows: capping the factor e^x at e is
right too); σ itself any σ > 0 (1e-300, 1e300, 6e307: no floor and no cap
on σ). Why does a long path mean "take bigger steps"?

Run ``python ex07_csa_step_size.py`` to check against the rule written out in
``checks/ex07_csa_step_size.py`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def csa_step_size(sigma, p_sigma, s):
    # ---- your code here ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex07_csa_step_size.py

    sys.exit(self_check("ex07_csa_step_size", csa_step_size))
