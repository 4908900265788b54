"""sep-CMA-ES (Ros & Hansen, PPSN 2008): CMA-ES with a diagonal covariance matrix.

Not in the paper. At n = 4868 (the Magman actor) full CMA-ES's covariance
learns at c₁ ≈ 8e-8 per generation, far too slowly for a 2000-episode
budget; keeping C diagonal lets the rates grow by (n + 2)/3 and makes a
generation O(n) in time and memory, as pycma's ``CMA_diagonal=True``.

:class:`SepCMAES` builds its constants and C₀ in ``__init__`` and overrides two
steps of :class:`~mini_drlcma.cmaes.CMAES` whole: the decomposition (a diagonal
C is its own: D = sqrt(C), and B stays None, the base class's B = I, so that
sampling and whitening are y = D z and z = y / D) and the covariance update
(only C's diagonal); :class:`SepStrategy` has the faster learning rates.
``tell`` is the same code.
"""

from __future__ import annotations

import numpy as np

from ..cmaes import CMAES, Strategy


class SepStrategy(Strategy):
    """The constants of CMA-ES, with the faster covariance rates of sep-CMA-ES."""

    def covariance_rates(self, n: int) -> tuple:
        c_1, c_mu = super().covariance_rates(n)
        c_1 *= (n + 2) / 3                                 # [Ros & Hansen 2008]
        return c_1, min(1 - c_1, c_mu * (n + 2) / 3)


class SepCMAES(CMAES):
    """CMA-ES with C kept diagonal: ``C`` and ``D`` are (n,) vectors, ``B`` is None."""

    def __init__(self, x0, sigma0, popsize=None, seed=0, **stop_options):
        super().__init__(x0, sigma0, popsize, seed, **stop_options)
        n = self.mean.size
        self.strategy = SepStrategy(n, popsize)            # differs: the rates
        self.C = np.ones(n)                                # differs: C₀ = I, as its diagonal

    def _update_eigen(self) -> None:
        self.D = np.sqrt(self.C)                           # B = I, every generation

    def update_covariance(self, Y, Z, h_sigma) -> None:
        """:meth:`CMAES.update_covariance` on the diagonal of C only (the last line differs)."""
        s, w, n = self.strategy, self.strategy.weights, self.mean.size
        mahalanobis_sq = np.einsum("ij,ij->i", Z, Z)
        w_circ = np.where(w >= 0, w, w * n / mahalanobis_sq)
        delta_h = (1 - h_sigma) * s.c_c * (2 - s.c_c)
        self.C *= 1 + s.c_1 * delta_h - s.c_1 - s.c_mu * w.sum()
        vectors = np.vstack([Y, self.p_c])
        coefs = np.append(s.c_mu * w_circ, s.c_1)
        self.C += coefs @ (vectors * vectors)              # the diagonal of Σ_k c_k v_k v_kᵀ

    def variances(self):
        return self.C
