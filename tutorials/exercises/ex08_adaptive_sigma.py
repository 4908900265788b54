"""Exercise 8 — the adaptive parameter-noise rule of [dB20] eq. 2.

Task: return the next σ: α σ if the measured action distance d ≤ δ
(explore more), σ / α otherwise (explore less).

Run ``python ex08_adaptive_sigma.py`` to check against the rule written out in
``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np

from checking import assert_close, run_check


def adapt_sigma(sigma, distance, delta, alpha=1.01):
    # ---- your code here ----
    raise NotImplementedError


def check(fn=adapt_sigma) -> bool:
    def compare():
        rng = np.random.default_rng(8)
        for _ in range(20):
            sigma, delta, alpha = rng.uniform(0.01, 1), rng.uniform(0.05, 0.5), rng.uniform(1.001, 1.2)
            for d in (delta, rng.uniform(0, 1)):
                expected = sigma * alpha if d <= delta else sigma / alpha   # [dB20] eq. 2
                assert_close(fn(sigma, d, delta, alpha), expected, f"sigma after d = {d:.3f}")
    return run_check("eq. 2 sigma rule", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
