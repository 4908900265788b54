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

Both bounds are Python floats, as they come (no rounding: returns may be
1e-300). n_boot ≥ 2; the stub's default n_boot = 2000 is the task's (the
check calls without it too).

Run ``python ex17_paired_bootstrap_ci.py`` to check against the five steps
written out with loops in ``checks/ex17_paired_bootstrap_ci.py``, on seeds that
differ much more from each other than the two methods do (exit code 0 on PASS,
1 on FAIL).
"""

import sys

import numpy as np


def paired_bootstrap_ci(returns_a, returns_b, rng, n_boot=2000):
    # ---- your code here: return low, high ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex17_paired_bootstrap_ci.py

    sys.exit(self_check("ex17_paired_bootstrap_ci", paired_bootstrap_ci))
