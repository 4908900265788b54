"""ex17: paired bootstrap 95 % CI of mean(A − B) by seed."""

import numpy as np


def paired_bootstrap_ci(returns_a, returns_b, rng, n_boot=2000):
    seeds = sorted(returns_a)
    d = np.array([returns_a[s] - returns_b[s] for s in seeds])     # (T,)
    idx = rng.integers(0, len(d), size=(n_boot, len(d)))            # seeds with replacement
    low, high = np.percentile(d[idx].mean(axis=1), [2.5, 97.5])
    return float(low), float(high)


def _paired_by_position(returns_a, returns_b, rng, n_boot=2000):
    d = np.array(list(returns_a.values())) - np.array(list(returns_b.values()))
    idx = rng.integers(0, len(d), size=(n_boot, len(d)))
    low, high = np.percentile(d[idx].mean(axis=1), [2.5, 97.5])
    return float(low), float(high)


def _unpaired(returns_a, returns_b, rng, n_boot=2000):
    seeds = sorted(returns_a)
    a = np.array([returns_a[s] for s in seeds])
    b = np.array([returns_b[s] for s in seeds])
    idx = rng.integers(0, len(a), size=(n_boot, len(a)))
    idx_b = rng.integers(0, len(b), size=(n_boot, len(b)))
    low, high = np.percentile(a[idx].mean(axis=1) - b[idx_b].mean(axis=1), [2.5, 97.5])
    return float(low), float(high)


def _quantiles(q_low, q_high, method="linear"):
    def ci(returns_a, returns_b, rng, n_boot=2000):
        seeds = sorted(returns_a)
        d = np.array([returns_a[s] - returns_b[s] for s in seeds])
        idx = rng.integers(0, len(d), size=(n_boot, len(d)))
        low, high = np.percentile(d[idx].mean(axis=1), [q_low, q_high], method=method)
        return float(low), float(high)
    return ci


def _b_minus_a(returns_a, returns_b, rng, n_boot=2000):
    return paired_bootstrap_ci(returns_b, returns_a, rng, n_boot)


def _normal_approximation(returns_a, returns_b, rng, n_boot=2000):
    d = np.array([returns_a[s] - returns_b[s] for s in sorted(returns_a)])
    half = 1.96 * d.std(ddof=1) / np.sqrt(len(d))
    return float(d.mean() - half), float(d.mean() + half)


def _seeds_unsorted(returns_a, returns_b, rng, n_boot=2000):
    d = np.array([returns_a[s] - returns_b[s] for s in returns_a])   # A's insertion order
    idx = rng.integers(0, len(d), size=(n_boot, len(d)))
    low, high = np.percentile(d[idx].mean(axis=1), [2.5, 97.5])
    return float(low), float(high)


SOLUTION = (paired_bootstrap_ci,)

WRONG = {
    "paired by position in the dicts, not by seed": (_paired_by_position,),
    "unpaired: A and B resampled independently": (_unpaired,),
    "5th and 95th percentiles (a 90 % interval)": (_quantiles(5, 95),),
    "the nearest rank instead of linear interpolation": (_quantiles(2.5, 97.5, "nearest"),),
    "B − A": (_b_minus_a,),
    "normal approximation mean ± 1.96 SE": (_normal_approximation,),
    "seeds in A's order, not sorted": (_seeds_unsorted,),
}
