"""The check of ex08: [dB20] eq. 2, one step, at d = δ (the tie), at the floats just above
and just below δ, and at random d; at σ far below and far above the usual, to 5e-324 and
1.6e308 (no floor, no cap); at δ of 1e-300 and 1e300 (no tolerance on the tie); with α left at
its default."""

import numpy as np

from checking import assert_allclose, assert_close

NAME = "eq. 2 sigma rule"
FUNCTIONS = ("adapt_sigma",)
SEED = 8
CASES = 20                                      # random (σ, δ, α), each at δ, around it, elsewhere


def distances(delta, rng):
    """The distances to try with this δ, and what the FAIL line calls each."""
    return ((delta, f"d = δ = {delta:.4f}, the tie: d ≤ δ multiplies σ by α"),
            (np.nextafter(delta, np.inf), f"d just above δ = {delta:.4f}: d > δ divides σ by α"),
            (np.nextafter(delta, 0.0), f"d just below δ = {delta:.4f}"),
            (rng.uniform(0, 1), None))


def compare(adapt_sigma, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for _ in range(cases):
        sigma, delta, alpha = rng.uniform(0.01, 1), rng.uniform(0.05, 0.5), rng.uniform(1.001, 1.2)
        for d, where in distances(delta, rng):
            expected = sigma * alpha if d <= delta else sigma / alpha   # [dB20] eq. 2
            where = where or f"d = {d:.3f}, δ = {delta:.3f}"
            assert_close(adapt_sigma(sigma, d, delta, alpha), expected, f"sigma ({where})")
    edges(adapt_sigma, rng)


def edges(adapt_sigma, rng):
    """σ of 1e-308–1e-4 and of 10–1.3e308, each way (the rule has no floor and no cap), and,
    with α = 2 (exact), σ of the smallest floats, 1e-323 to 5e-324 and back, and of 8e307 to
    1.6e308 and back; δ of
    1e-300 and 1e300, d at it and one float above it (no tolerance on the tie, absolute or
    relative); α not given (the default, 1.01); d = 0 (an unchanged action: σ grows)."""
    for sigma in (10 ** rng.uniform(-8, -4), 10 ** rng.uniform(1, 3),
                  10 ** rng.uniform(-300, -10), 10 ** rng.uniform(10, 300), 1e-307, 1e307,
                  1e-308, 1.3e308):                   # σ / 1.1 subnormal; σ · 1.1 > 1e308
        for d, expected in ((0.05, sigma * 1.1), (0.3, sigma / 1.1)):
            assert_allclose(adapt_sigma(sigma, d, 0.1, 1.1), expected, 1e-9, 0.0,
                            f"sigma (σ = {sigma:.3g}, d = {d}, δ = 0.1: eq. 2 has no floor and "
                            "no cap)")
    for sigma, d, expected in ((1e-323, 0.3, 5e-324), (5e-324, 0.05, 1e-323),
                               (8e307, 0.05, 1.6e308), (1.6e308, 0.3, 8e307)):
        assert_allclose(adapt_sigma(sigma, d, 0.1, 2.0), expected, 1e-9, 0.0,  # α = 2: exact
                        f"sigma (σ = {sigma:.3g}, d = {d}, δ = 0.1, α = 2: eq. 2 has no floor and "
                        "no cap, down to the smallest float, 5e-324, up to 1.6e308)")
    for delta in (1e-300, 1e300):
        for d, expected in ((delta, 0.4 * 1.1), (np.nextafter(delta, np.inf), 0.4 / 1.1)):
            assert_close(adapt_sigma(0.4, d, delta, 1.1), expected,
                         f"sigma (δ = {delta:g}, d {'=' if d == delta else 'one float above'} δ: "
                         "d ≤ δ exactly, no tolerance)")
    assert_close(adapt_sigma(0.2, 0.05, 0.1), 0.2 * 1.01, "sigma (α not given: its default, 1.01)")
    assert_close(adapt_sigma(0.3, 0.0, 0.1, 1.05), 0.3 * 1.05, "sigma (d = 0 ≤ δ: σ grows)")
