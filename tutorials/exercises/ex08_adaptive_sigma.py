"""Exercise 8 — the adaptive parameter-noise rule of [dB20] eq. 2.

Task: return the next σ: α σ if the measured action distance d ≤ δ
(explore more), σ / α otherwise (explore less).

Run ``python ex08_adaptive_sigma.py`` to check against
``mini_drlcma.param_noise.AdaptiveSigma``.
"""

import numpy as np

from checking import assert_close, run_check


def adapt_sigma(sigma, distance, delta, alpha=1.01):
    # ---- your code here ----
    raise NotImplementedError


def check(fn=adapt_sigma) -> bool:
    from mini_drlcma.param_noise import AdaptiveSigma

    def compare():
        rng = np.random.default_rng(8)
        for _ in range(20):
            sigma, delta, alpha = rng.uniform(0.01, 1), rng.uniform(0.05, 0.5), rng.uniform(1.001, 1.2)
            for d in (delta, rng.uniform(0, 1)):
                rule = AdaptiveSigma(sigma, delta, alpha)
                assert_close(fn(sigma, d, delta, alpha), rule.update(d), f"sigma after d = {d:.3f}")
    return run_check("eq. 2 sigma rule", compare)


if __name__ == "__main__":
    check()
