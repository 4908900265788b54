"""The interval rule of mini_drlcma.study.intervals: Student's t quantiles against a textbook
table, the rule on 2, 3, 9 and 10 seeds."""

import math

import numpy as np
import pytest

from mini_drlcma.study.intervals import (bootstrap_ci, interval_key, interval_name, mean_ci,
                                         mean_interval, t_quantile)


@pytest.mark.parametrize("df, textbook", [(1, 12.706), (2, 4.303), (3, 3.182), (4, 2.776),
                                          (9, 2.262), (29, 2.045)])
def test_t_quantile_is_the_textbook_table(df, textbook):
    """The two-sided 95 % column of a printed t table (t(0.975; df))."""
    assert abs(t_quantile(0.975, df) - textbook) < 5e-4


def test_t_quantile_is_scipys_at_other_levels_too():
    stats = pytest.importorskip("scipy.stats")
    for df in (1, 2, 3, 5, 9, 30, 100):
        for p in (0.9, 0.975, 0.995, 1 - 0.05 / 42):
            assert t_quantile(p, df) == pytest.approx(stats.t.ppf(p, df), rel=1e-7)


def test_two_seeds_give_their_own_values_not_their_range_as_an_interval():
    values = [-0.6395, -0.3520]        # 07 --lab's DDPG alone, seeds 0 and 1 (docs/results.md)
    assert mean_interval(values).low is None
    lo, hi = bootstrap_ci(values, np.random.default_rng(0))     # what the tables printed before
    assert (lo, hi) == (min(values), max(values))
    assert mean_ci(values, signed=False) == "-0.4957 (seeds -0.6395, -0.3520)"
    assert mean_ci([0.0061]) == "+0.0061"                         # one seed: the value alone
    assert interval_name(2) == "2 seeds: too few for an interval"
    assert "too few seeds for an interval" in interval_key([2])


def test_three_seeds_give_the_student_t_interval():
    values = [1.0, 2.0, 6.0]           # mean 3, s = √7; t(0.975; 2) = 4.303 from the table
    half = 4.303 * math.sqrt(7) / math.sqrt(3)
    ci = mean_interval(values)
    assert ci.mean == 3 and ci.low == pytest.approx(3 - half, abs=1e-3)
    assert ci.high == pytest.approx(3 + half, abs=1e-3)
    lo, hi = bootstrap_ci(values, np.random.default_rng(0))
    assert ci.low < 1 and ci.high > 6 and 1 <= lo < hi <= 6   # the bootstrap stays inside
    assert mean_ci(values) == f"+3.0000 [{ci.low:+.4f}, {ci.high:+.4f}]"
    assert mean_ci(values) == "+3.0000 [-3.5724, +9.5724]"
    assert interval_name(3) == "95 % t, 3 seeds"


def test_nine_seeds_use_t_and_ten_the_papers_percentile_bootstrap():
    values = np.random.default_rng(5).normal(size=10)
    nine = mean_interval(values[:9])
    half = t_quantile(0.975, 8) * values[:9].std(ddof=1) / 3
    assert nine.high - nine.mean == pytest.approx(half)
    ten = mean_interval(values)
    assert (ten.low, ten.high) == bootstrap_ci(values, np.random.default_rng(0))
    assert interval_name(10) == "95 % bootstrap, 10 seeds"
    assert interval_key([10, 4]).startswith("[low, high]: 95 % t, 4 seeds; [low, high]: 95 % "
                                            "bootstrap, 10 seeds")


def test_a_curve_band_follows_the_rule_per_episode():
    curves = np.random.default_rng(1).normal(size=(4, 30))      # 4 seeds × 30 episodes
    band = mean_interval(curves)
    half = t_quantile(0.975, 3) * curves.std(axis=0, ddof=1) / 2
    assert np.allclose(band.high - band.mean, half) and band.low.shape == (30,)
    assert mean_interval(curves[:2]).low is None
