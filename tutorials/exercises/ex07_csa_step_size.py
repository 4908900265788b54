"""Exercise 7 — CMA-ES: cumulative step-size adaptation (CSA).

Task: return the new step size

    σ ← σ · exp( min(1, (c_σ / d_σ) · (‖p_σ‖ / E‖N(0, I)‖ − 1)) )   [H16 eq. 44]

given the *updated* path p_σ (n,) and the Strategy ``s`` (s.c_sigma,
s.d_sigma, s.chi_n). [H16] eq. 44 has no ``min``: the cap at 1 (σ grows by
at most a factor e per generation) is Hansen's ``purecma`` safeguard, which
``CMAES.tell`` uses too. Why does a long path mean "take bigger steps"?

Run ``python ex07_csa_step_size.py`` to check against ``CMAES.tell``.
"""

import sys

import numpy as np

from checking import assert_close, run_check


def csa_step_size(sigma, p_sigma, s):
    # ---- your code here ----
    raise NotImplementedError


def check(fn=csa_step_size) -> bool:
    from mini_drlcma.cmaes import CMAES

    def compare():
        es = CMAES(3 * np.ones(5), 1.0, seed=6)
        for _ in range(10):
            sigma = es.sigma
            X = es.ask()
            es.tell(X, np.sum(X * X, axis=1))
            assert_close(fn(sigma, es.p_sigma, es.strategy), es.sigma, "sigma")
    return run_check("CSA step-size update", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
