"""The check of ex08: [dB20] eq. 2, one step, at d = δ and at random d."""

import numpy as np

from checking import assert_close

NAME = "eq. 2 sigma rule"
FUNCTIONS = ("adapt_sigma",)
SEED = 8
CASES = 20                                      # random (σ, δ, α), each at d = δ and another d


def compare(adapt_sigma, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for _ in range(cases):
        sigma, delta, alpha = rng.uniform(0.01, 1), rng.uniform(0.05, 0.5), rng.uniform(1.001, 1.2)
        for d in (delta, rng.uniform(0, 1)):
            expected = sigma * alpha if d <= delta else sigma / alpha   # [dB20] eq. 2
            assert_close(adapt_sigma(sigma, d, delta, alpha), expected, f"sigma after d = {d:.3f}")
