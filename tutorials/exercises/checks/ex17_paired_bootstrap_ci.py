"""The check of ex17: the five steps written out with loops, on seeds that differ much more
from each other than the two methods do."""

import math

import numpy as np

from checking import assert_close

NAME = "paired bootstrap CI"
FUNCTIONS = ("paired_bootstrap_ci",)
SEED = 17
CASES = ((12, 2000), (5, 333), (30, 1000))      # (seeds T, n_boot)


def percentile(sorted_values, q):
    """The q-th percentile of an ascending list, interpolating linearly between ranks."""
    position = q / 100 * (len(sorted_values) - 1)
    below = math.floor(position)
    above = min(below + 1, len(sorted_values) - 1)
    frac = position - below
    return sorted_values[below] * (1 - frac) + sorted_values[above] * frac


def bounds(d, idx):
    """Steps 4–5: the mean of d over each row of idx, then the 2.5th and 97.5th percentiles."""
    means = sorted(sum(d[i] for i in row) / len(row) for row in idx)
    return percentile(means, 2.5), percentile(means, 97.5)


def reference(returns_a, returns_b, rng, n_boot):
    """The five steps with loops."""
    seeds = sorted(returns_a)
    d = [returns_a[s] - returns_b[s] for s in seeds]
    return bounds(d, rng.integers(0, len(seeds), size=(n_boot, len(seeds))))


def drawn_as_columns(returns_a, returns_b, rng, n_boot):
    """The bounds of a right answer whose draws are not the prescribed ones: idx drawn as
    (T, n_boot), bootstrap sample j in column j."""
    seeds = sorted(returns_a)
    d = [returns_a[s] - returns_b[s] for s in seeds]
    return bounds(d, rng.integers(0, len(seeds), size=(len(seeds), n_boot)).T)


def results(rng, n_seeds):
    """Final returns of two methods: a large per-seed difficulty shared by both, A better
    than B by about 0.3. B's dict lists the seeds in another order than A's."""
    seeds = rng.choice(1000, n_seeds, replace=False)
    difficulty = rng.normal(0, 5, n_seeds)
    a = {int(s): float(h + 0.3 + rng.normal(0, 0.2)) for s, h in zip(seeds, difficulty)}
    b = {int(s): float(h + rng.normal(0, 0.2)) for s, h in zip(seeds, difficulty)}
    b = dict(reversed(list(b.items())))
    return a, b


def compare(paired_bootstrap_ci, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for n_seeds, n_boot in cases:
        a, b = results(rng, n_seeds)
        run_seed = int(rng.integers(1 << 30))
        low, high = paired_bootstrap_ci(a, b, np.random.default_rng(run_seed), n_boot=n_boot)
        expected = reference(a, b, np.random.default_rng(run_seed), n_boot)
        what = f"({n_seeds} seeds, {n_boot} bootstrap samples)"
        assert isinstance(low, float) and isinstance(high, float), "return two floats"
        if not np.allclose((low, high), expected, rtol=1e-9, atol=1e-12):
            other = drawn_as_columns(a, b, np.random.default_rng(run_seed), n_boot)
            assert not np.allclose((low, high), other, rtol=1e-9, atol=1e-12), \
                (f"the answer's random draws differ from the prescribed calls {what}: its "
                 "bounds are those of idx drawn as (T, n_boot); step 3 draws idx = "
                 "rng.integers(0, T, size=(n_boot, T)) in ONE call, row j bootstrap sample j")
        assert_close(low, expected[0], f"lower bound {what}")
        assert_close(high, expected[1], f"upper bound {what}")
