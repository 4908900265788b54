"""The check of ex17: the five steps written out with loops, on seeds that differ much more
from each other than the two methods do; bounds that differ are matched against the common
mistakes of the pairing, the resampling and the percentile, and the one that fits is named."""

import math

import numpy as np

from checking import assert_allclose, assert_close, call_again_changed

NAME = "paired bootstrap CI"
FUNCTIONS = ("paired_bootstrap_ci",)
SEED = 17
CASES = ((12, 2000), (5, 333), (30, 1000), (10, 400, 1e15))   # (seeds T, n_boot[, offset])
AGAIN = ((12, 2000),)           # last: the first T and n_boot again, new draws (nothing kept)


def percentile(sorted_values, q):
    """The q-th percentile of an ascending list, interpolating linearly between ranks."""
    return at_position(sorted_values, q / 100 * (len(sorted_values) - 1))


def at_position(sorted_values, position):
    """The value at ``position`` of an ascending list, interpolating linearly between ranks."""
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


def differences(returns_a, returns_b, seeds=sorted):
    """Steps 1–2: d_i = A − B seed by seed, the seeds in the order ``seeds`` gives."""
    return [returns_a[s] - returns_b[s] for s in seeds(returns_a)]


def draws(rng, T, n_boot):
    """Step 3, as prescribed."""
    return rng.integers(0, T, size=(n_boot, T))


def drawn_as_columns(returns_a, returns_b, rng, n_boot):
    """The bounds of a right answer whose draws are not the prescribed ones: idx drawn as
    (T, n_boot), bootstrap sample j in column j."""
    d = differences(returns_a, returns_b)
    return bounds(d, rng.integers(0, len(d), size=(len(d), n_boot)).T)


def unpaired(returns_a, returns_b, rng, n_boot):
    seeds = sorted(returns_a)
    idx_a, idx_b = draws(rng, len(seeds), n_boot), draws(rng, len(seeds), n_boot)
    means = sorted(sum(returns_a[seeds[i]] for i in row_a) / len(seeds)
                   - sum(returns_b[seeds[i]] for i in row_b) / len(seeds)
                   for row_a, row_b in zip(idx_a, idx_b))
    return percentile(means, 2.5), percentile(means, 97.5)


def paired_by(pairs):
    """The bounds of d built by ``pairs(returns_a, returns_b)`` instead of steps 1–2."""
    def ci(returns_a, returns_b, rng, n_boot):
        d = pairs(returns_a, returns_b)
        return bounds(d, draws(rng, len(d), n_boot))
    return ci


def percentiles_by(pick):
    """The bounds with ``pick(means, n_boot)`` instead of step 5's linear percentiles."""
    def ci(returns_a, returns_b, rng, n_boot):
        d = np.array(differences(returns_a, returns_b))
        return pick(np.sort(d[draws(rng, len(d), n_boot)].mean(axis=1)), n_boot)
    return ci


PAIRING = "step 1: A − B seed by seed, the seeds sorted ascending"
PERCENTILE = "step 5: the 2.5th and 97.5th percentiles, interpolated linearly"
MISTAKES = [     # (what is off, whose bounds, the task's rule, the bounds)
    ("the pairing", "seeds taken in returns_a's order", PAIRING,
     paired_by(lambda a, b: differences(a, b, seeds=list))),
    ("the pairing", "A and B paired by their positions in the dicts", PAIRING,
     paired_by(lambda a, b: [x - y for x, y in zip(a.values(), b.values())])),
    ("the pairing", "seeds sorted as strings", PAIRING,
     paired_by(lambda a, b: differences(a, b, seeds=lambda r: sorted(r, key=str)))),
    ("the pairing", "the differences sorted by value", PAIRING,
     paired_by(lambda a, b: sorted(differences(a, b)))),
    ("the pairing", "A's and B's values each sorted, then paired", PAIRING,
     paired_by(lambda a, b: [x - y for x, y in zip(sorted(a.values()), sorted(b.values()))])),
    ("the pairing", "A and B resampled with two independent draws",
     "steps 2–4: one draw resamples the differences, A and B of a seed together", unpaired),
    ("the sign", "B − A", "the task: the mean difference A − B",
     paired_by(lambda a, b: differences(b, a))),
    ("the resampling", "idx drawn as (T, n_boot), sample j in column j",
     "step 3 draws idx = rng.integers(0, T, size=(n_boot, T)) in ONE call, row j bootstrap "
     "sample j", drawn_as_columns),
    ("the percentile", "the 5th and 95th percentiles (a 90 % interval)", PERCENTILE,
     percentiles_by(lambda m, n: tuple(np.percentile(m, [5, 95])))),
    ("the percentile", "the percentile at position q/100 · n_boot (no − 1)", PERCENTILE,
     percentiles_by(lambda m, n: tuple(at_position(m, min(q / 100 * n, n - 1))
                                       for q in (2.5, 97.5)))),
    ("the percentile", "the ranks round(q/100 · (n_boot − 1)) (the nearest, not interpolated)",
     PERCENTILE, percentiles_by(lambda m, n: tuple(m[round(q / 100 * (n - 1))]
                                                   for q in (2.5, 97.5)))),
] + [("the percentile", f"np.percentile's method {method!r}", PERCENTILE,
      percentiles_by(lambda m, n, method=method: tuple(np.percentile(m, [2.5, 97.5],
                                                                     method=method))))
     for method in ("nearest", "lower", "higher", "midpoint", "weibull", "hazen",
                    "median_unbiased", "normal_unbiased", "inverted_cdf",
                    "averaged_inverted_cdf", "closest_observation", "interpolated_inverted_cdf")
] + [("the percentile", "the ranks int(0.025 n_boot) and int(0.975 n_boot) − 1", PERCENTILE,
      percentiles_by(lambda m, n: (m[int(0.025 * n)], m[int(0.975 * n) - 1])))]


def diagnosis(mine, returns_a, returns_b, run_seed, n_boot):
    """(what is off, whose bounds, the rule) of the first mistake whose bounds are the
    answer's, its "whose" naming every mistake of that kind that gives the same bounds here
    (at n_boot = 2000 the position q/100 · n_boot and method 'higher' do; the ranks
    round(q/100 · (n_boot − 1)), int(0.025 n_boot) and int(0.975 n_boot) − 1 and method
    'nearest' too), or None."""
    found = [(off, whose, rule) for off, whose, rule, ci in MISTAKES
             if np.allclose(mine, ci(returns_a, returns_b, np.random.default_rng(run_seed),
                                     n_boot), rtol=1e-9, atol=1e-12)]
    if not found:
        return None
    off, _, rule = found[0]
    return off, either([whose for kind, whose, _ in found if kind == off]), rule


def either(names) -> str:
    """``names`` joined by "or", np.percentile's methods named together."""
    prefix = "np.percentile's method "
    methods = [name[len(prefix):] for name in names if name.startswith(prefix)]
    names = [name for name in names if not name.startswith(prefix)]
    return " or ".join(names + ([prefix + " or ".join(methods)] if methods else []))


def results(rng, n_seeds, offset=0.0):
    """Final returns of two methods: a large per-seed difficulty shared by both, A better
    than B by about 0.3, both shifted by ``offset`` (near 1e15 the means of A and of B
    cancel in their difference; the differences by seed do not). B's dict lists the seeds
    in another order than A's."""
    seeds = rng.choice(1000, n_seeds, replace=False)
    difficulty = offset + rng.normal(0, 5, n_seeds)
    a = {int(s): float(h + 0.3 + rng.normal(0, 0.2)) for s, h in zip(seeds, difficulty)}
    b = {int(s): float(h + rng.normal(0, 0.2)) for s, h in zip(seeds, difficulty)}
    b = dict(reversed(list(b.items())))
    return a, b


def compare(paired_bootstrap_ci, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    compare_cases(paired_bootstrap_ci, rng, cases)
    a, b = results(rng, 8)
    run_seed = int(rng.integers(1 << 30))
    mine = paired_bootstrap_ci(a, b, np.random.default_rng(run_seed))
    assert_close(np.asarray(mine, dtype=float), reference(a, b, np.random.default_rng(run_seed), 2000),
                 "the interval (8 seeds, n_boot not given: its default, 2000)")
    compare_extremes(paired_bootstrap_ci, rng)
    compare_cases(paired_bootstrap_ci, rng, AGAIN)


def compare_cases(paired_bootstrap_ci, rng, cases):
    """The bounds of each case (T seeds, n_boot[, offset]) against the reference's."""
    for n_seeds, n_boot, *offset in cases:
        a, b = results(rng, n_seeds, *offset)
        run_seed = int(rng.integers(1 << 30))
        run_rng = np.random.default_rng(run_seed)
        low, high = paired_bootstrap_ci(a, b, run_rng, n_boot=n_boot)
        call_again_changed(lambda a, b, rng: paired_bootstrap_ci(a, b, rng, n_boot=n_boot),
                           (a, b, run_rng))         # the same dicts and rng: a new draw
        expected = reference(a, b, np.random.default_rng(run_seed), n_boot)
        what = f"({n_seeds} seeds, {n_boot} bootstrap samples" + (
            f", returns near {offset[0]:g}: average the differences by seed, the means of A "
            "and of B cancel in theirs)" if offset else ")")
        assert isinstance(low, float) and isinstance(high, float), "return two floats"
        if not np.allclose((low, high), expected, rtol=1e-9, atol=1e-12):
            found = diagnosis((low, high), a, b, run_seed, n_boot)
            if found and found[0] == "the resampling":
                raise AssertionError(
                    f"the answer's random draws differ from the prescribed calls {what}: its "
                    f"bounds are those of {found[1]}; {found[2]}")
            if found:
                raise AssertionError(
                    f"lower bound {what}: {found[0]} is off, the bounds are those of {found[1]} "
                    f"({found[2]})\n answer    ({low!r}, {high!r})\n reference {expected!r}")
        assert_close(low, expected[0], f"lower bound {what}")
        assert_close(high, expected[1], f"upper bound {what}")


def compare_extremes(paired_bootstrap_ci, rng):
    """Returns × 1e-300 (bounds of about 1e-301: no rounding, compared relatively), and n_boot =
    2, the fewest the task allows (step 5's positions 0.025 and 0.975)."""
    a, b = results(rng, 9)
    a, b = ({s: r * 1e-300 for s, r in x.items()} for x in (a, b))
    run_seed = int(rng.integers(1 << 30))
    mine = paired_bootstrap_ci(a, b, np.random.default_rng(run_seed), n_boot=500)
    assert_allclose(np.asarray(mine, dtype=float),
                    reference(a, b, np.random.default_rng(run_seed), 500), 1e-9, 0.0,
                    "the interval (9 seeds, returns × 1e-300: the bounds as they come, no "
                    "rounding)")
    a, b = results(rng, 6)
    run_seed = int(rng.integers(1 << 30))
    mine = paired_bootstrap_ci(a, b, np.random.default_rng(run_seed), n_boot=2)
    assert_close(np.asarray(mine, dtype=float), reference(a, b, np.random.default_rng(run_seed), 2),
                 "the interval (6 seeds, n_boot = 2: step 5's positions 0.025 and 0.975)")
