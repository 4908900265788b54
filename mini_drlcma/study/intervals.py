"""The interval of a mean over seeds, as every table and figure of the studies prints it.

One rule (docs/results.md, "Intervals with few seeds"), in :func:`mean_interval`:

- 10 seeds or more: the paper's 95 % percentile bootstrap ([dB20] Figs. 3–4);
- 3 to 9 seeds: the Student-t interval, mean ± t(0.975; n − 1) · s / √n;
- 1 or 2 seeds: no interval. The seeds' own values are printed instead: a
  percentile bootstrap of two values is just their range.

:func:`mean_ci` writes a mean and its interval as a table's cell,
:func:`interval_key` the line under the table that says what the interval is,
:func:`interval_name` the same in a few words, for a figure's title or legend.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

BOOTSTRAP_SEEDS = 10   # from 10 seeds on: the paper's percentile bootstrap
T_SEEDS = 3            # from 3 to 9 seeds: Student's t; fewer: the seeds' values only
WHY = 'docs/results.md, "Intervals with few seeds"'


class Interval(NamedTuple):
    """A mean over seeds and its bounds (None with too few seeds for an interval)."""
    mean: np.ndarray
    low: np.ndarray | None
    high: np.ndarray | None
    seeds: int


def bootstrap_ci(values: np.ndarray, rng, n_boot: int = 1000, level: float = 0.95):
    """Percentile-bootstrap bounds of the mean over the first axis of ``values`` (T, ...)."""
    values = np.asarray(values, dtype=np.float64)
    idx = rng.integers(0, len(values), (n_boot, len(values)))
    means = values[idx].mean(axis=1)                                   # (n_boot, ...)
    return tuple(np.quantile(means, [(1 - level) / 2, (1 + level) / 2], axis=0))


def t_cdf(x: float, df: int, steps: int = 2000) -> float:
    """Student's t CDF at x ≥ 0: 1/2 plus the density's integral from 0 to x (Simpson's
    rule). The density is Γ((ν+1)/2) / (√(νπ) Γ(ν/2)) · (1 + t²/ν)^(−(ν+1)/2), ν = ``df``."""
    log_norm = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    t = np.linspace(0.0, x, steps + 1)
    density = np.exp(log_norm - (df + 1) / 2 * np.log1p(t * t / df))
    weights = np.ones(steps + 1)
    weights[1:-1:2], weights[2:-1:2] = 4, 2                      # Simpson: 1 4 2 4 … 2 4 1
    return 0.5 + float(weights @ density) * x / (3 * steps)


def t_quantile(p: float, df: int) -> float:
    """The p-quantile (1/2 < p < 1) of Student's t with ``df`` degrees of freedom: the x
    where :func:`t_cdf` reaches p, by bisection."""
    low, high = 0.0, 1.0
    while t_cdf(high, df) < p:
        low, high = high, 2 * high
    for _ in range(60):
        middle = (low + high) / 2
        low, high = (middle, high) if t_cdf(middle, df) < p else (low, middle)
    return (low + high) / 2


def mean_interval(values, level: float = 0.95, rng=None) -> Interval:
    """The mean over the first axis of ``values`` (T seeds, ...) and its interval by the
    rule of this module; the bootstrap draws from ``rng`` (default: seed 0)."""
    values = np.asarray(values, dtype=np.float64)
    n, mean = len(values), values.mean(axis=0)
    if n >= BOOTSTRAP_SEEDS:
        rng = np.random.default_rng(0) if rng is None else rng
        low, high = bootstrap_ci(values, rng, level=level)
        return Interval(mean, low, high, n)
    if n >= T_SEEDS:
        half = t_quantile((1 + level) / 2, n - 1) * values.std(axis=0, ddof=1) / math.sqrt(n)
        return Interval(mean, mean - half, mean + half, n)
    return Interval(mean, None, None, n)


def interval_name(seeds: int) -> str:
    """What the interval of a mean over ``seeds`` seeds is, in a few words."""
    if seeds >= BOOTSTRAP_SEEDS:
        return f"95 % bootstrap, {seeds} seeds"
    if seeds >= T_SEEDS:
        return f"95 % t, {seeds} seeds"
    return f"{seeds} seed{'s' * (seeds > 1)}: too few for an interval"


def interval_key(counts) -> str:
    """The line under a table whose cells are means over ``counts`` seeds (one count per
    cell, or a set of them): what its brackets or parentheses hold."""
    parts = []
    for n in sorted(set(counts)):
        if n >= T_SEEDS:
            parts.append(f"[low, high]: {interval_name(n)}")
        elif n == 2:
            parts.append("(seeds a, b): the 2 seeds' own values, too few seeds for an interval")
        else:
            parts.append("1 seed: no interval")
    return "; ".join(parts) + f" ({WHY})"


def mean_ci(values, digits: int = 4, signed: bool = True, rng=None) -> str:
    """A table's cell: "mean [low, high]" of ``values`` (one per seed) by the rule of this
    module, "mean (seeds a, b)" for two, the mean alone for one or a non-finite value, "-"
    for none. ``signed``: a "+" before positive numbers (for differences; returns are
    printed without it). The table's :func:`interval_key` says what the brackets hold."""
    values = np.asarray(values, dtype=float)
    form = f"{'+' if signed else ''}.{digits}f"
    if len(values) == 0:
        return "-"
    if len(values) == 1 or not np.all(np.isfinite(values)):
        return f"{np.mean(values):{form}}"
    ci = mean_interval(values, rng=rng)
    if ci.low is None:
        return f"{ci.mean:{form}} (seeds {', '.join(f'{v:{form}}' for v in values)})"
    return f"{ci.mean:{form}} [{ci.low:{form}}, {ci.high:{form}}]"
