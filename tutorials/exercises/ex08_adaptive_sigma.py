"""Exercise 8 — the adaptive parameter-noise rule of [dB20] eq. 2.

Task: return the next σ: α σ if the measured action distance d ≤ δ
(explore more), σ / α otherwise (explore less), for any σ > 0 (the rule
has no floor and no cap: σ may be 1e-308, subnormal down to 5e-324, or
1.6e308), d ≥ 0 and δ > 0 (as ``mini_drlcma.param_noise``'s
AdaptiveSigma requires), d ≤ δ exactly (no tolerance: δ may be 1e-300);
α defaults to 1.01, as the stub has it.

Run ``python ex08_adaptive_sigma.py`` to check against the rule written out in
``checks/ex08_adaptive_sigma.py`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def adapt_sigma(sigma, distance, delta, alpha=1.01):
    # ---- your code here ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex08_adaptive_sigma.py

    sys.exit(self_check("ex08_adaptive_sigma", adapt_sigma))
