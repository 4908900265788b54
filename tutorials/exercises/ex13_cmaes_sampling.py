"""Exercise 13 — CMA-ES: sampling a generation from N(m, σ² C).

With C = B D² Bᵀ (B (n, n): orthonormal eigenvectors of C in its columns, D
(n,): square roots of the eigenvalues, each between 0.01 and 10 here, every
one as it is: no floor), a generation of λ candidates is

    z_k ~ N(0, I)                                               [H16 eq. 38]
    y_k = B D z_k        ~ N(0, C)                              [H16 eq. 39]
    x_k = m + σ y_k      ~ N(m, σ² C)                           [H16 eq. 40]

Task: return ``(Y, X)``, both (λ, n) (λ = 1 and n = 1 too), row k holding
y_k and x_k, new arrays at every call (a caller keeps the previous
generation: the next must not change it). Draw all the z_k in ONE call, Z =
rng.standard_normal((lam, n)) (row k is z_k), and nothing more from rng (the
next generation continues its stream), so that your numbers and the check's
match. (D z_k scales the coordinates, B then rotates them.)

Run ``python ex13_cmaes_sampling.py`` to check against the three equations
written out candidate by candidate in ``checks/ex13_cmaes_sampling.py`` (exit
code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def sample_population(mean, sigma, B, D, lam, rng):
    # ---- your code here: return Y, X ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex13_cmaes_sampling.py

    sys.exit(self_check("ex13_cmaes_sampling", sample_population))
