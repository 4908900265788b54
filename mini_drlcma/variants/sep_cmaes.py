"""sep-CMA-ES (Ros & Hansen, PPSN 2008): CMA-ES with a diagonal covariance matrix.

Not in the paper. At n = 4868 (the Magman actor) full CMA-ES's covariance
learns at c₁ ≈ 8e-8 per generation, far too slowly for a 2000-episode
budget; keeping C diagonal lets the rates grow by (n + 2)/3 and makes a
generation O(n) in time and memory, as pycma's ``CMA_diagonal=True``.

:class:`SepCMAES` overrides four steps of :class:`~mini_drlcma.cmaes.CMAES`:
the learning rates, C₀ (its diagonal), the decomposition (a diagonal C is its own:
D = sqrt(C), and B stays None, the base class's B = I, so that sampling and
whitening are y = D z and z = y / D), and the covariance update (only C's
diagonal). ``tell`` is the same code.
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

    diagonal = True
    strategy_class = SepStrategy

    def initial_covariance(self, n):
        return np.ones(n), None, np.ones(n)               # C₀ = I, as its diagonal

    def _update_eigen(self) -> None:
        self.D = np.sqrt(self.C)                           # B = I

    def add_to_covariance(self, vectors, coefs):
        self.C += coefs @ (vectors * vectors)              # the diagonal of Σ_k c_k v_k v_kᵀ

    def variances(self):
        return self.C
