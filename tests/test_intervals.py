"""The interval rule of mini_drlcma.study.intervals: Student's t quantiles against a textbook
table, the rule on 2, 3, 9 and 10 seeds, and the shipped 10-seed tables unchanged."""

import importlib.util
import json
import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from mini_drlcma.study.intervals import (bootstrap_ci, interval_key, interval_name, mean_ci,
                                         mean_interval, t_quantile)

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTED = (ROOT / "docs" / "results.md").read_text().replace("−", "-")
SWITCH_STUDY = DOCUMENTED[DOCUMENTED.index("## When to switch"):
                          DOCUMENTED.index("## The authors' code's Fig. 3")]


def tutorial(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tutorials" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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


def paired_rows(maxima: dict) -> list:
    """Tutorial 07's rows (name, results, wall, config, seeds), seeds 0, 1, …"""
    return [(name, [SimpleNamespace(returns=[m]) for m in values], None, None,
             list(range(len(values)))) for name, values in maxima.items()]


@pytest.mark.parametrize("seeds", [2, 3, 10])
def test_tutorial_07s_paired_differences_follow_the_rule(seeds, capsys):
    rng = np.random.default_rng(seeds)
    alone = rng.normal(-0.5, 0.2, seeds)
    tuned = alone + rng.normal(0.01, 0.005, seeds)    # the seeds differ more than the arms
    tutorial("07_paper_magman_experiment").paired_differences(
        paired_rows({"DDPG alone": alone, "tuned": tuned}))
    line, key = capsys.readouterr().out.splitlines()
    d = tuned - alone
    if seeds == 2:
        assert line.endswith(f"{d.mean():+.4f} (seeds {d[0]:+.4f}, {d[1]:+.4f})")
        assert "[" not in line and "too few seeds for an interval" in key
    else:   # 3 seeds: the textbook's t(0.975; 2) = 4.303; 10: the paper's bootstrap
        lo, hi = ((d.mean() - 4.303 * d.std(ddof=1) / math.sqrt(3),
                   d.mean() + 4.303 * d.std(ddof=1) / math.sqrt(3)) if seeds == 3
                  else bootstrap_ci(d, np.random.default_rng(0)))
        printed = [float(x) for x in re.findall(r"[+-]\d\.\d{4}", line.split(": ")[-1])]
        assert printed == pytest.approx([d.mean(), lo, hi], abs=1e-4)
        assert interval_name(seeds) in key
    assert f"paired by seed, {seeds} seeds" in line


def test_the_documented_ten_seed_switch_table_is_what_the_rule_prints(capsys):
    """docs/results.md's 10-seed switch-study table, cell by cell, from the shipped rows."""
    switch = tutorial("09_when_to_switch")
    switch.report(switch.read_cells(ROOT / "docs" / "switch" / "cells.csv"))
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith(("switch ", "DDPG", "CMA-ES"))]
    assert len(rows) == 22
    for line in rows:
        cells = [c.strip() for c in line.split("  ") if c.strip() and c.strip() != "-"]
        name, numbers = cells[0], cells[1:]
        documented = next(r for r in SWITCH_STUDY.splitlines() if r.startswith(f"| {name} |"))
        assert all(f"| {n} |" in documented for n in numbers if "[" in n), (line, documented)
    assert "[low, high]: 95 % bootstrap, 10 seeds" in out


def test_the_documented_ten_seed_tighter_table_is_what_the_rule_prints():
    arms = json.loads((ROOT / "docs" / "tighter" / "experiment.json").read_text())
    for name, arm in arms.items():
        line = (f"{name:<46} {mean_ci(arm['max_returns'], signed=False):>28} "
                f"{mean_ci(arm['areas'], signed=False):>28}")
        assert line in DOCUMENTED, line


def test_the_shipped_four_seed_table2_rows_get_student_t_intervals(capsys):
    """Table 2's 4 seeds: t(0.975; 3) = 3.182 · s / 2 around the mean, from the shipped rows."""
    table2 = tutorial("10_table2_as_the_paper_ran_it")
    rows = table2.read_cells(ROOT / "docs" / "table2" / "cells.csv")
    table2.report(rows)
    out = capsys.readouterr().out
    cell = [r for r in rows if r["cell"] == "switch 1000000, eps0 0.1"]
    gain = np.array([r["rescored_test"] - r["theta_test"] for r in cell])
    half = 3.182 * gain.std(ddof=1) / 2
    assert len(gain) == 4
    assert f"{gain.mean():+.2f} [{gain.mean() - half:+.2f}, {gain.mean() + half:+.2f}]" in out
    assert "[low, high]: 95 % t, 4 seeds" in out


def test_the_figures_draw_an_interval_only_where_the_rule_gives_one():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mini_drlcma.study.experiment import draw_curves, draw_max_returns
    rng = np.random.default_rng(2)

    def trials(n):
        return [SimpleNamespace(returns=list(rng.normal(size=50))) for _ in range(n)]
    fig, (two, four, maxima) = plt.subplots(1, 3)
    draw_curves(two, {"A": trials(2)})
    draw_curves(four, {"A": trials(4)})
    assert not two.collections and len(two.lines) == 3          # the mean and each seed's curve
    assert len(four.collections) == 1 and len(four.lines) == 1  # the mean and its t band
    assert four.get_legend().get_texts()[0].get_text() == "A (95 % t, 4 seeds)"
    draw_max_returns(maxima, {"A": trials(2), "B": trials(2)})
    assert maxima.get_title().endswith("2 seeds: too few for an interval")
    plt.close(fig)
