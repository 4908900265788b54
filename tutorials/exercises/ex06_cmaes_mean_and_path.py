"""Exercise 6 — CMA-ES: recombination and the step-size evolution path.

Task: given the population's steps Y_sorted (λ, n), best first, where
y_i = (x_i − m)/σ, return (new_mean, new_p_sigma):

    ⟨y⟩_w = Σ_{i ≤ μ} w_i y_i                                   [H16 eq. 41]
    m ← m + c_m σ ⟨y⟩_w                                         [H16 eq. 42]
    p_σ ← (1 − c_σ) p_σ + sqrt(c_σ (2 − c_σ) μ_eff) C^{-1/2} ⟨y⟩_w   [H16 eq. 43]

with C^{-1/2} = B diag(1/D) Bᵀ (B: eigenvectors of C, D: square roots of
its eigenvalues). ``s`` is the optimiser's Strategy (s.weights, s.mu,
s.c_m, s.c_sigma, s.mu_eff).

Run ``python ex06_cmaes_mean_and_path.py`` to check against ``CMAES.tell``.
"""

import sys

import numpy as np

from checking import assert_close, run_check


def mean_and_path(mean, sigma, p_sigma, Y_sorted, s, B, D):
    # ---- your code here: return new_mean, new_p_sigma ----
    raise NotImplementedError


def check(fn=mean_and_path) -> bool:
    from mini_drlcma.cmaes import CMAES

    def compare():
        es = CMAES(np.ones(6), 0.7, seed=5)
        f = lambda x: float(np.sum(np.arange(1, 7) * x * x))  # noqa: E731
        for _ in range(8):
            mean, sigma, p_sigma = es.mean.copy(), es.sigma, es.p_sigma.copy()
            X = es.ask()
            # the eigendecomposition this generation sampled with (B None: B = I, not stored)
            B, D = (np.eye(6) if es.B is None else es.B.copy()), es.D.copy()
            fx = np.array([f(x) for x in X])
            Y_sorted = es._asked[1][np.argsort(fx, kind="stable")]
            new_mean, new_path = fn(mean, sigma, p_sigma, Y_sorted, es.strategy, B, D)
            es.tell(X, fx)
            assert_close(new_mean, es.mean, "mean")
            assert_close(new_path, es.p_sigma, "p_sigma")
    return run_check("CMA-ES mean and evolution path", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
