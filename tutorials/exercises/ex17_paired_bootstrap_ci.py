"""Exercise 17 — the paired bootstrap confidence interval of an equal-budget comparison.

To say "DDPG → CMA-ES beats DDPG alone at the same budget" the two methods are
run on the same seeds, and a seed that is hard for one is usually hard for
the other: compare them seed by seed (a *paired* comparison), with
bootstrapped 95 % confidence bounds as the paper's figures use ([dB20] sec. 5,
Figs. 3–4). Task: return ``(low, high)`` for the mean difference A − B:

    1. seeds s_1 < … < s_T: the keys of ``returns_a`` (``returns_b`` has the
       same keys, maybe in another order), sorted ascending
    2. d_i = returns_a[s_i] − returns_b[s_i]                (difference by seed)
    3. idx = rng.integers(0, T, size=(n_boot, T))           (ONE call: resample
       seeds with replacement; row j is bootstrap sample j)
    4. m_j = (1/T) Σ_i d[idx[j, i]]                         (n_boot means)
    5. low, high = the 2.5th and 97.5th percentiles of the m_j, with linear
       interpolation (NumPy's default): the q-th percentile of the sorted
       means m_(0) ≤ … ≤ m_(n_boot−1) lies at position q/100 · (n_boot − 1).

Both bounds are Python floats.

Run ``python ex17_paired_bootstrap_ci.py`` to check against the five steps
written out with loops in ``check``, on seeds that differ much more from
each other than the two methods do (exit code 0 on PASS, 1 on FAIL).
"""

import math
import sys

import numpy as np

from checking import assert_close, run_check


def paired_bootstrap_ci(returns_a, returns_b, rng, n_boot=2000):
    # ---- your code here: return low, high ----
    raise NotImplementedError


def percentile(sorted_values, q):
    """The q-th percentile of an ascending list, interpolating linearly between ranks."""
    position = q / 100 * (len(sorted_values) - 1)
    below = math.floor(position)
    above = min(below + 1, len(sorted_values) - 1)
    frac = position - below
    return sorted_values[below] * (1 - frac) + sorted_values[above] * frac


def reference(returns_a, returns_b, rng, n_boot):
    """The five steps with loops."""
    seeds = sorted(returns_a)
    d = [returns_a[s] - returns_b[s] for s in seeds]
    idx = rng.integers(0, len(seeds), size=(n_boot, len(seeds)))
    means = sorted(sum(d[i] for i in row) / len(seeds) for row in idx)
    return percentile(means, 2.5), percentile(means, 97.5)


def results(rng, n_seeds):
    """Final returns of two methods: a large per-seed difficulty shared by both, A better
    than B by about 0.3. B's dict lists the seeds in another order than A's."""
    seeds = rng.choice(1000, n_seeds, replace=False)
    difficulty = rng.normal(0, 5, n_seeds)
    a = {int(s): float(h + 0.3 + rng.normal(0, 0.2)) for s, h in zip(seeds, difficulty)}
    b = {int(s): float(h + rng.normal(0, 0.2)) for s, h in zip(seeds, difficulty)}
    b = dict(reversed(list(b.items())))
    return a, b


def check(fn=paired_bootstrap_ci) -> bool:
    def compare():
        rng = np.random.default_rng(17)
        for n_seeds, n_boot in ((12, 2000), (5, 333), (30, 1000)):
            a, b = results(rng, n_seeds)
            seed = int(rng.integers(1 << 30))
            low, high = fn(a, b, np.random.default_rng(seed), n_boot=n_boot)
            expected = reference(a, b, np.random.default_rng(seed), n_boot)
            what = f"({n_seeds} seeds, {n_boot} bootstrap samples)"
            assert isinstance(low, float) and isinstance(high, float), "return two floats"
            assert_close(low, expected[0], f"lower bound {what}")
            assert_close(high, expected[1], f"upper bound {what}")
    return run_check("paired bootstrap CI", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
