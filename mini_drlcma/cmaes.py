"""CMA-ES from scratch, with the default settings of Hansen's tutorial [H16].

The (μ/μ_W, λ)-CMA-ES with active covariance update (negative recombination
weights), cumulative step-size adaptation (CSA) and a lazy
eigendecomposition, as in pycma — the implementation the paper uses
([dB20] sec. 5). Read it beside [H16], "Algorithm summary" (eqs. 38–58).

Usage::

    es = CMAES(x0, sigma0, seed=0)
    while not es.stop():
        X = es.ask()                           # (λ, n)
        es.tell(X, np.array([f(x) for x in X]))  # minimise f
    es.best_x, es.best_f

The search distribution is N(m, σ² C) with C = B D² Bᵀ (B orthonormal
eigenvectors, D the square roots of the eigenvalues).

Read :meth:`CMAES.tell` first: it is where all the real work is done, in five
headed steps, each line with its [H16] equation; :class:`Strategy` holds the
constants it reads. sep-CMA-ES (a diagonal C) is
:class:`mini_drlcma.variants.sep_cmaes.SepCMAES`, a subclass that overrides the
decomposition (:meth:`CMAES._update_eigen`) and step 4 of ``tell``
(:meth:`CMAES.update_covariance`) whole.

Differences from the paper's pycma
----------------------------------
1. Only the tutorial's defaults: no boundary handling, no restarts, no
   noise handling. pycma's TPA step-size rule is not implemented either;
   pycma's default with a full covariance, as here, is CSA (it switches to
   TPA only with ``CMA_diagonal=True`` and n > 299), so CSA at every n is
   what the paper's pycma ran on Magman.
2. c_μ is [H16] eq. 58 as written; pycma adds a small ``rankmu_offset`` to
   μ_eff − 2 in its numerator (a slightly larger c_μ at small μ_eff).
3. Fewer stopping criteria (those listed in :meth:`CMAES.stop`).
4. So that CMA-ES can run long past convergence (the fine-tuning runs on
   a budget, whatever ``stop`` says): the step-size change of one generation
   is capped at a factor e (as Hansen's ``purecma``), and C's eigenvalues
   are floored at λ_max / 10¹⁴ when it is decomposed.
"""

from __future__ import annotations

import math

import numpy as np

MAX_CONDITION = 1e14  # the largest axis ratio² of C that sampling uses (see _update_eigen)


class Strategy:
    """The static constants of [H16] Table 1 / eqs. 48–58, for dimension n and population λ."""

    def __init__(self, n: int, popsize: int | None = None):
        self.n = n
        self.popsize = lam = popsize if popsize is not None else 4 + int(3 * math.log(n))  # eq. 48
        self.mu = mu = lam // 2                                                # eq. 48
        w_prime = math.log((lam + 1) / 2) - np.log(np.arange(1, lam + 1))      # eq. 49
        pos, neg = w_prime[:mu], w_prime[mu:]
        self.mu_eff = pos.sum() ** 2 / (pos ** 2).sum()                        # eq. 49 (μ_eff)
        mu_eff_neg = neg.sum() ** 2 / (neg ** 2).sum()                         # eq. 49 (μ_eff⁻)
        self.c_m = 1.0                                                         # eq. 54
        self.c_sigma = (self.mu_eff + 2) / (n + self.mu_eff + 5)               # eq. 55
        self.d_sigma = (1 + 2 * max(0.0, math.sqrt((self.mu_eff - 1) / (n + 1)) - 1)
                        + self.c_sigma)                                        # eq. 55
        self.c_c = (4 + self.mu_eff / n) / (n + 4 + 2 * self.mu_eff / n)       # eq. 56
        self.c_1, self.c_mu = self.covariance_rates(n)                         # eqs. 57–58
        alpha_neg = min(1 + self.c_1 / self.c_mu,                              # eq. 50
                        1 + 2 * mu_eff_neg / (self.mu_eff + 2),                # eq. 51
                        (1 - self.c_1 - self.c_mu) / (n * self.c_mu))          # eq. 52
        self.weights = np.where(w_prime >= 0, w_prime / pos.sum(),
                                alpha_neg * w_prime / -neg[neg < 0].sum())     # eq. 53
        self.chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))       # E‖N(0, I)‖
        # lazy eigendecomposition: refresh B, D every this many generations (pycma's rule)
        self.eigen_every = max(1, int(1 / (10 * n * (self.c_1 + self.c_mu))))

    def covariance_rates(self, n: int) -> tuple:
        """(c₁, c_μ), the learning rates of the rank-one and rank-μ updates."""
        alpha_cov = 2.0
        c_1 = alpha_cov / ((n + 1.3) ** 2 + self.mu_eff)                       # eq. 57
        c_mu = min(1 - c_1, alpha_cov * (self.mu_eff - 2 + 1 / self.mu_eff)
                   / ((n + 2) ** 2 + alpha_cov * self.mu_eff / 2))             # eq. 58
        return c_1, c_mu


class CMAES:
    """The CMA evolution strategy, ask/tell interface, minimisation.

    Parameters
    ----------
    x0 : (n,) array, initial mean m₀
    sigma0 : float > 0, initial step size σ₀
    popsize : int ≥ 2 or None, population λ; None gives 4 + ⌊3 ln n⌋ [H16 eq. 48]
    seed : int, seed of the generator that draws all samples
    ftarget, maxfevals, tolfun, tolx, tolconditioncov : float or None
        Stopping thresholds (see :meth:`stop`); None switches a criterion off.
    """

    def __init__(self, x0, sigma0, popsize=None, seed=0, *, ftarget=None,
                 maxfevals=None, tolfun=1e-11, tolx=1e-11, tolconditioncov=1e14):
        x0 = np.array(x0, dtype=np.float64)
        if x0.ndim != 1 or x0.size < 1 or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be a finite, non-empty 1-D array, got shape {x0.shape}")
        if not (np.isfinite(sigma0) and sigma0 > 0):
            raise ValueError(f"sigma0 must be positive and finite, got {sigma0}")
        if popsize is not None and popsize < 2:
            raise ValueError(f"popsize must be at least 2 (or None), got {popsize}")
        n = x0.size
        self.strategy = Strategy(n, popsize)
        self.options = dict(ftarget=ftarget, maxfevals=maxfevals, tolfun=tolfun, tolx=tolx,
                            tolconditioncov=tolconditioncov)
        self.rng = np.random.default_rng(seed)
        self.seed, self.mean, self.sigma = seed, x0, float(sigma0)
        # C₀ = I = B D² Bᵀ; B = None stands for B = I until the first eigendecomposition:
        # its (n, n) products are skipped, which gives the same numbers
        self.C, self.B, self.D = np.eye(n), None, np.ones(n)
        self.p_sigma, self.p_c = np.zeros(n), np.zeros(n)           # evolution paths
        self.generation, self.evaluations, self.eigen_generation = 0, 0, 0
        self.best_x, self.best_f = x0.copy(), math.inf
        self.f_history = []  # best f of each generation (for tolfun)
        self._asked = None   # (X, Y) of the last ask, until told

    @property
    def popsize(self) -> int:
        return self.strategy.popsize

    @property
    def pending(self) -> tuple | None:
        """``(X, Y)`` of the last :meth:`ask` not yet told, or None: the candidates X
        (λ, n) and their steps Y (λ, n), x_k = m + σ y_k, which :meth:`tell` learns
        from. Saved and set back by a checkpoint (:mod:`mini_drlcma.study.runtime`), so
        that a generation asked before the save can be told after it."""
        return self._asked

    @pending.setter
    def pending(self, asked: tuple | None) -> None:
        self._asked = None if asked is None else tuple(np.array(a, dtype=np.float64)
                                                       for a in asked)

    # --- sampling ---------------------------------------------------------

    def _update_eigen(self) -> None:
        """B, D from the symmetrised C (lazy: only every ``eigen_every`` generations)."""
        if self.generation - self.eigen_generation < self.strategy.eigen_every:
            return
        self.C += self.C.T
        self.C *= 0.5
        self.B = None  # release the old eigenvectors before eigh allocates the new ones
        eigvals, self.B = np.linalg.eigh(self.C)
        # floor the eigenvalues at λ_max / MAX_CONDITION: past that, eigh's small
        # eigenvalues are rounding noise and C^{-1/2} y would blow p_σ and σ up
        self.D = np.sqrt(np.maximum(eigvals, eigvals.max() / MAX_CONDITION))
        self.eigen_generation = self.generation

    def ask(self) -> np.ndarray:
        """Sample λ candidates x_k = m + σ B D z_k, z_k ~ N(0, I). Returns (λ, n)."""
        self._update_eigen()
        Z = self.rng.standard_normal((self.popsize, self.mean.size))  # eq. 38
        Y = self.directions(Z)                                       # eq. 39
        X = self.mean + self.sigma * Y                               # eq. 40
        self._asked = (X, Y)
        return X.copy()

    def directions(self, Z: np.ndarray) -> np.ndarray:
        """y_k = B D z_k ~ N(0, C) for the rows of Z (λ, n)."""
        if self.B is None:                                           # B = I: y_k = D z_k
            return Z * self.D
        return (Z * self.D) @ self.B.T                               # (λ, n) @ (n, n)

    # --- the update -------------------------------------------------------

    def _check_tell(self, X, f) -> np.ndarray:
        if self._asked is None:
            raise ValueError("tell() needs a population from ask() first")
        asked_X = self._asked[0]
        if np.shape(X) != asked_X.shape:
            raise ValueError(f"X must have shape {asked_X.shape}, got {np.shape(X)}")
        if not np.array_equal(X, asked_X):
            raise ValueError("X must be the population returned by the last ask(), in order")
        f = np.asarray(f, dtype=np.float64)
        if f.shape != (self.popsize,):
            raise ValueError(f"f must have shape ({self.popsize},), got {f.shape}")
        bad = np.flatnonzero(~np.isfinite(f))
        if bad.size:
            raise ValueError(f"f must be finite; NaN/inf at indices {bad.tolist()}")
        return f

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        """Update m, σ, C from the fitness values ``f`` (λ,) of the asked ``X`` (λ, n)."""
        f = self._check_tell(X, f)
        s, (_, Y), self._asked = self.strategy, self._asked, None
        n, mu, w = self.mean.size, s.mu, s.weights

        # 1. sort by fitness (best first)
        order = np.argsort(f, kind="stable")
        Y = Y[order]
        self.evaluations += f.size
        self.generation += 1
        self.f_history.append(float(f[order[0]]))
        if f[order[0]] < self.best_f:
            self.best_f, self.best_x = float(f[order[0]]), X[order[0]].copy()

        # 2. recombination: move the mean
        y_w = w[:mu] @ Y[:mu]                                   # eq. 41: (μ,) @ (μ, n)
        self.mean = self.mean + s.c_m * self.sigma * y_w        # eq. 42

        # 3. cumulation: evolution paths
        Z, Cinv_half_yw = self.whiten(Y, w[:mu])                # z_i = D⁻¹ Bᵀ y_i, C^{-1/2} ⟨y⟩_w
        self.p_sigma = ((1 - s.c_sigma) * self.p_sigma
                        + math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff) * Cinv_half_yw)  # eq. 43
        norm_ps = np.linalg.norm(self.p_sigma)
        h_sigma = float(norm_ps / math.sqrt(1 - (1 - s.c_sigma) ** (2 * self.generation))
                        < (1.4 + 2 / (n + 1)) * s.chi_n)        # stall of p_c, [H16] p. 28
        self.p_c = ((1 - s.c_c) * self.p_c
                    + h_sigma * math.sqrt(s.c_c * (2 - s.c_c) * s.mu_eff) * y_w)  # eq. 45

        # 4. covariance update: rank-one + active rank-μ (eqs. 46–47)
        self.update_covariance(Y, Z, h_sigma)

        # 5. step-size update (CSA), its change capped at a factor e as in purecma
        self.sigma *= math.exp(min(1.0, s.c_sigma / s.d_sigma * (norm_ps / s.chi_n - 1)))  # eq. 44
        self._check_state()

    def whiten(self, Y: np.ndarray, w_mu: np.ndarray) -> tuple:
        """(Z, C^{-1/2} ⟨y⟩_w): the rows of Y (λ, n) as z_i = D⁻¹ Bᵀ y_i (so ‖z_i‖ is the
        Mahalanobis length of y_i), and C^{-1/2} = B D⁻¹ Bᵀ applied to the weighted mean of
        the best μ rows with weights ``w_mu``. C^{-1/2} itself is never formed."""
        if self.B is None:                                      # B = I: z_i = y_i / D
            Z = Y / self.D
            return Z, w_mu @ Z[:len(w_mu)]
        Z = (Y @ self.B) / self.D                               # (λ, n) @ (n, n)
        return Z, self.B @ (w_mu @ Z[:len(w_mu)])               # C^{-1/2} ⟨y⟩_w = B z_w

    def update_covariance(self, Y: np.ndarray, Z: np.ndarray, h_sigma: float) -> None:
        """Step 4 of :meth:`tell`: C ← decay·C + c₁ p_c p_cᵀ + c_μ Σ_i w°_i y_i y_iᵀ
        [H16 eqs. 46–47], the rank-one and active rank-μ terms as one matrix product.
        Y, Z (λ, n): the sorted steps and their whitened z_i; ``h_sigma`` 0 or 1."""
        s, w, n = self.strategy, self.strategy.weights, self.mean.size
        mahalanobis_sq = np.einsum("ij,ij->i", Z, Z)            # ‖C^{-1/2} y_i‖² = ‖z_i‖²
        w_circ = np.where(w >= 0, w, w * n / mahalanobis_sq)    # eq. 46
        delta_h = (1 - h_sigma) * s.c_c * (2 - s.c_c)           # [H16] p. 28
        self.C *= 1 + s.c_1 * delta_h - s.c_1 - s.c_mu * w.sum()  # eq. 47, decay term
        vectors = np.vstack([Y, self.p_c])                      # (λ+1, n)
        coefs = np.append(s.c_mu * w_circ, s.c_1)               # rank-μ and rank-one weights
        self.C += (vectors.T * coefs) @ vectors                 # eq. 47: (n, λ+1) @ (λ+1, n)

    def variances(self) -> np.ndarray:
        """The diagonal of C (n,)."""
        return np.diag(self.C)

    def _check_state(self) -> None:
        """Raise FloatingPointError, naming what, if σ, C or the mean stopped being finite."""
        for name in ("sigma", "mean", "C"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise FloatingPointError(f"CMA-ES {name} became non-finite at generation "
                                         f"{self.generation}")
        if not self.sigma > 0:
            raise FloatingPointError(f"CMA-ES sigma fell to {self.sigma} at generation "
                                     f"{self.generation}")

    # --- termination --------------------------------------------------------

    def stop(self) -> dict:
        """The stopping criteria that fired, as ``{name: threshold}`` (empty: go on).

        ftarget: best f ≤ ftarget. maxfevals: evaluations ≥ maxfevals.
        tolfun: the best f of the last 10 + ⌈30n/λ⌉ generations spans < tolfun.
        tolx: σ·max(sqrt(diag C), |p_c|) < tolx. tolconditioncov: cond(C) ≥ threshold (C is floored at MAX_CONDITION).
        """
        o, fired = self.options, {}
        if o["ftarget"] is not None and self.best_f <= o["ftarget"]:
            fired["ftarget"] = o["ftarget"]
        if o["maxfevals"] is not None and self.evaluations >= o["maxfevals"]:
            fired["maxfevals"] = o["maxfevals"]
        window = 10 + math.ceil(30 * self.mean.size / self.popsize)
        recent = self.f_history[-window:]
        if (o["tolfun"] is not None and len(self.f_history) >= window
                and max(recent) - min(recent) < o["tolfun"]):
            fired["tolfun"] = o["tolfun"]
        if o["tolx"] is not None and self.generation > 0:
            scale = max(np.sqrt(self.variances()).max(), np.abs(self.p_c).max())
            if self.sigma * scale < o["tolx"]:
                fired["tolx"] = o["tolx"]
        if o["tolconditioncov"] is not None and (self.D.max() / self.D.min()) ** 2 >= o["tolconditioncov"]:
            fired["tolconditioncov"] = o["tolconditioncov"]
        return fired


def fmin(f, x0, sigma0, popsize=None, seed=0, **stop_options) -> CMAES:
    """Minimise ``f`` (maps an (n,) array to a float) until a stopping criterion fires.

    ``stop_options`` are the thresholds of :class:`CMAES`; give ``maxfevals``
    or ``ftarget`` for a budget. Returns the optimiser (see ``best_x``, ``best_f``).
    """
    es = CMAES(x0, sigma0, popsize=popsize, seed=seed, **stop_options)
    while not es.stop():
        X = es.ask()
        es.tell(X, np.array([f(x) for x in X]))
    return es
