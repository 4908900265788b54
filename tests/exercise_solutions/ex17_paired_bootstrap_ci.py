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


def _from_differences(make_d, dtype=float):
    def ci(returns_a, returns_b, rng, n_boot=2000):
        d = np.asarray(make_d(returns_a, returns_b), dtype=dtype)
        idx = rng.integers(0, len(d), size=(n_boot, len(d)))
        low, high = np.percentile(d[idx].mean(axis=1), [2.5, 97.5])
        return float(low), float(high)
    return ci


def _index_percentile(returns_a, returns_b, rng, n_boot=2000):
    d = np.array([returns_a[s] - returns_b[s] for s in sorted(returns_a)])
    means = np.sort(d[rng.integers(0, len(d), size=(n_boot, len(d)))].mean(axis=1))
    return float(means[int(0.025 * n_boot)]), float(means[int(0.975 * n_boot) - 1])


def _rounded_ranks(returns_a, returns_b, rng, n_boot=2000):
    """The bounds at the ranks round(q/100 · (n_boot − 1)): the nearest, not interpolated."""
    d = np.array([returns_a[s] - returns_b[s] for s in sorted(returns_a)])
    means = np.sort(d[rng.integers(0, len(d), size=(n_boot, len(d)))].mean(axis=1))
    return tuple(float(means[round(q / 100 * (n_boot - 1))]) for q in (2.5, 97.5))


def _position_without_minus_1(returns_a, returns_b, rng, n_boot=2000):
    """The q-th percentile at position q/100 · n_boot (no − 1), interpolated linearly."""
    d = np.array([returns_a[s] - returns_b[s] for s in sorted(returns_a)])
    means = np.sort(d[rng.integers(0, len(d), size=(n_boot, len(d)))].mean(axis=1))

    def at(q):
        position = min(q / 100 * n_boot, n_boot - 1)
        below = int(position)
        above = min(below + 1, n_boot - 1)
        return float(means[below] + (position - below) * (means[above] - means[below]))
    return at(2.5), at(97.5)


def _choice_and_hand_percentile(returns_a, returns_b, rng, n_boot=2000, separately=False):
    """rng.choice(T, ...) (the same draws as rng.integers(0, T, ...)); the percentile by
    hand; with ``separately``, the mean difference as mean(A) − mean(B) of each resample
    (near 1e15 the two means cancel)."""
    seeds = sorted(returns_a)
    a = np.array([returns_a[s] for s in seeds])
    b = np.array([returns_b[s] for s in seeds])
    idx = rng.choice(len(seeds), size=(n_boot, len(seeds)))
    means = np.sort(a[idx].mean(axis=1) - b[idx].mean(axis=1) if separately
                    else (a - b)[idx].mean(axis=1))

    def at(q):
        position = q / 100 * (n_boot - 1)
        below = int(np.floor(position))
        above = min(below + 1, n_boot - 1)
        return float(means[below] + (position - below) * (means[above] - means[below]))
    return at(2.5), at(97.5)


def _one_call_per_sample(returns_a, returns_b, rng, n_boot=2000):
    """n_boot calls of rng.integers(0, T, T): the same stream as one (n_boot, T) call."""
    seeds = sorted(returns_a)
    d = [returns_a[s] - returns_b[s] for s in seeds]
    means = [np.mean([d[i] for i in rng.integers(0, len(d), len(d))]) for _ in range(n_boot)]
    return float(np.quantile(means, 0.025)), float(np.quantile(means, 0.975))


def _kept_by_identity(function):
    """``function``, its results kept by the identity of its arguments (held, so that no id is
    reused; numbers by value): stale once the caller changes an array in place and calls again."""
    kept = {}

    def answer(*args, **kwargs):
        key = (*(a if type(a) in (int, float) else id(a) for a in args),
               *sorted(kwargs.items()))
        if key not in kept:
            kept[key] = (args, function(*args, **kwargs))
        return kept[key][1]
    return answer


def _indices_kept(returns_a, returns_b, rng, n_boot=2000, _kept={}):
    """The bootstrap indices drawn once per (T, n_boot) and reused on later calls."""
    seeds = sorted(returns_a)
    d = np.array([returns_a[s] - returns_b[s] for s in seeds])
    if (len(d), n_boot) not in _kept:
        _kept[len(d), n_boot] = rng.integers(0, len(d), size=(n_boot, len(d)))
    low, high = np.percentile(d[_kept[len(d), n_boot]].mean(axis=1), [2.5, 97.5])
    return float(low), float(high)


SOLUTION = (paired_bootstrap_ci,)

RIGHT = {
    "rng.choice, the percentile by hand": (_choice_and_hand_percentile,),
    "n_boot calls of rng.integers(0, T, T), np.quantile": (_one_call_per_sample,),
}

# what the check's FAIL line says is off, for the mistakes it can tell
KIND_OF = {"paired by position in the dicts, not by seed": "the pairing",
           "unpaired: A and B resampled independently": "the pairing",
           "seeds in A's order, not sorted": "the pairing", "seeds sorted as strings": "the pairing",
           "the differences sorted by value": "the pairing",
           "A's and B's values each sorted, then paired": "the pairing",
           "5th and 95th percentiles (a 90 % interval)": "the percentile",
           "the nearest rank instead of linear interpolation": "the percentile",
           "np.percentile's method 'lower'": "the percentile",
           "np.percentile's method 'weibull'": "the percentile",
           "the ranks int(0.025 n) and int(0.975 n) − 1": "the percentile", "B − A": "the sign",
           "the percentile at position q/100 · n_boot (no − 1)": "the percentile",
           "the ranks round(q/100 · (n_boot − 1)), not interpolated": "the percentile"}

WRONG = {
    "mean(A) − mean(B) of each resample, not the mean of the differences (they cancel near 1e15)":
        (lambda a, b, rng, n_boot=2000: _choice_and_hand_percentile(a, b, rng, n_boot, True),),
    "n_boot's default changed to 1000": (lambda a, b, rng, n_boot=1000:
                                         paired_bootstrap_ci(a, b, rng, n_boot),),
    "paired by position in the dicts, not by seed": (_paired_by_position,),
    "unpaired: A and B resampled independently": (_unpaired,),
    "5th and 95th percentiles (a 90 % interval)": (_quantiles(5, 95),),
    "the nearest rank instead of linear interpolation": (_quantiles(2.5, 97.5, "nearest"),),
    "B − A": (_b_minus_a,),
    "normal approximation mean ± 1.96 SE": (_normal_approximation,),
    "seeds in A's order, not sorted": (_seeds_unsorted,),
    "seeds sorted as strings": (_from_differences(
        lambda a, b: [a[s] - b[s] for s in sorted(a, key=str)]),),
    "the differences sorted by value": (_from_differences(
        lambda a, b: sorted(a[s] - b[s] for s in a)),),
    "A's and B's values each sorted, then paired": (_from_differences(
        lambda a, b: np.sort(list(a.values())) - np.sort(list(b.values()))),),
    "np.percentile's method 'lower'": (_quantiles(2.5, 97.5, "lower"),),
    "np.percentile's method 'weibull'": (_quantiles(2.5, 97.5, "weibull"),),
    "the ranks int(0.025 n) and int(0.975 n) − 1": (_index_percentile,),
    "the percentile at position q/100 · n_boot (no − 1)": (_position_without_minus_1,),
    "the ranks round(q/100 · (n_boot − 1)), not interpolated": (_rounded_ranks,),
    "the differences in float32": (_from_differences(
        lambda a, b: [a[s] - b[s] for s in sorted(a)], dtype=np.float32),),
    "the bounds rounded to 10 decimals":
        (lambda a, b, rng, n_boot=2000: tuple(round(x, 10)
                                              for x in paired_bootstrap_ci(a, b, rng, n_boot)),),
    "bounds below 1e-25 in size flushed to 0":
        (lambda a, b, rng, n_boot=2000: tuple(0.0 if abs(x) < 1e-25 else x for x in paired_bootstrap_ci(a, b, rng, n_boot)),),
    'the bounds kept by the identity of the dicts and the rng':
        (_kept_by_identity(paired_bootstrap_ci),),
    'the bootstrap indices drawn once per (T, n_boot), reused later':
        (_indices_kept,),
}
