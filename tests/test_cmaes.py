"""CMA-ES: convergence on known optima, invariants, determinism, exact resume, bad input."""

import json
import math

import numpy as np
import pytest

from mini_drlcma.cmaes import CMAES, Strategy, fmin
from mini_drlcma.study.runtime import cmaes_from_state, cmaes_state
from mini_drlcma.variants.sep_cmaes import SepCMAES

N = 6
ROTATION, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((N, N)))
SCALES = 1e6 ** (np.arange(N) / (N - 1))

PROBLEMS = {
    "sphere": (lambda x: float(x @ x), np.zeros(N)),
    "ellipsoid": (lambda x: float(SCALES @ (x * x)), np.zeros(N)),
    "rotated ellipsoid": (lambda x: float(SCALES @ (ROTATION @ x) ** 2), np.zeros(N)),
    "rosenbrock": (lambda x: float(np.sum(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2)),
                   np.ones(N)),
}


def until_stop(es, f):
    """ask/tell ``es`` on ``f`` until a stopping criterion fires (``fmin`` for any class)."""
    while not es.stop():
        X = es.ask()
        es.tell(X, np.array([f(x) for x in X]))
    return es



def ellipsoid(x):
    return float(1e6 ** (np.arange(x.size) / (x.size - 1)) @ (x * x))


def rosenbrock(x):
    return float(np.sum(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


R10, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((10, 10)))
# n = 10, f < 1e-8: the budget is 1.5 × pycma's median evaluations (README, Speed), so a
# change that makes CMA-ES much slower fails; x0 = 3·1, σ0 = 1; Rosenbrock x0 = 0, σ0 = 0.5
BUDGETS = {
    "sphere": (lambda x: float(x @ x), 3.0, 1.0, 1.5 * 1493),
    "ellipsoid": (ellipsoid, 3.0, 1.0, 1.5 * 4131),
    "rotated ellipsoid": (lambda x: ellipsoid(R10 @ x), 3.0, 1.0, 1.5 * 4104),
    "rosenbrock": (rosenbrock, 0.0, 0.5, 1.5 * 5181),
}


@pytest.mark.parametrize("name", BUDGETS)
@pytest.mark.slow
def test_converges_within_the_expected_number_of_evaluations(name):
    f, start, sigma0, budget = BUDGETS[name]
    used = []
    for seed in range(3):
        es = fmin(f, start * np.ones(10), sigma0, seed=seed, ftarget=1e-8, maxfevals=20_000)
        used.append(es.evaluations if es.best_f < 1e-8 else math.inf)
    assert np.median(used) <= budget, used
    optimum = np.ones(10) if name == "rosenbrock" else np.zeros(10)
    es = fmin(f, start * np.ones(10), sigma0, seed=int(np.argmin(used)), ftarget=1e-8,
              maxfevals=20_000)
    assert np.abs(es.best_x - optimum).max() < 1e-3
    assert es.stop() == {"ftarget": 1e-8}


def test_sep_cmaes_on_the_separable_ellipsoid():
    used = [until_stop(SepCMAES(3 * np.ones(10), 1.0, seed=s, ftarget=1e-8,
                               maxfevals=20_000), ellipsoid).evaluations for s in range(3)]
    assert np.median(used) <= 1.5 * SEP_PYCMA_MEDIAN_10, used
    es = SepCMAES(np.ones(40), 1.0, seed=0)
    assert es.C.shape == (40,) and es.B is None      # O(n) memory: the diagonal only
    s_full, s_sep = Strategy(40), es.strategy
    assert s_sep.c_1 == pytest.approx(s_full.c_1 * 42 / 3)    # Ros & Hansen: × (n + 2)/3
    assert s_sep.c_mu == pytest.approx(min(1 - s_sep.c_1, s_full.c_mu * 42 / 3))
    for _ in range(30):
        X = es.ask()
        es.tell(X, [ellipsoid(x) for x in X])
        assert np.all(es.C > 0) and es.sigma > 0


SEP_PYCMA_MEDIAN_10 = 2280  # pycma 4.6 CMA_diagonal=True, n = 10, 21 seeds (bench_cmaes.py --sep)


@pytest.mark.slow
def test_runs_long_past_convergence_without_overflow():
    # seed 6 ends in Rosenbrock's local optimum; thousands of generations later σ used to overflow
    es = CMAES(np.zeros(10), 0.5, seed=6)
    fired = {}
    for _ in range(5000):
        X = es.ask()
        es.tell(X, [rosenbrock(x) for x in X])
        fired = fired or es.stop()
        assert math.isfinite(es.sigma) and es.sigma > 0
    assert fired                                       # it had converged long before
    assert np.all(np.isfinite(es.C))


# --- one full tell against [H16]'s equations, written out here ---------------------------

def h16_constants(n, lam):
    """[H16] Table 1 and eqs. 48–58, written out independently of cmaes.Strategy."""
    mu = lam // 2
    w_prime = np.array([math.log((lam + 1) / 2) - math.log(i) for i in range(1, lam + 1)])
    mu_eff = w_prime[:mu].sum() ** 2 / (w_prime[:mu] ** 2).sum()
    mu_eff_neg = w_prime[mu:].sum() ** 2 / (w_prime[mu:] ** 2).sum()
    c_sigma = (mu_eff + 2) / (n + mu_eff + 5)
    d_sigma = 1 + 2 * max(0, math.sqrt((mu_eff - 1) / (n + 1)) - 1) + c_sigma
    c_c = (4 + mu_eff / n) / (n + 4 + 2 * mu_eff / n)
    c_1 = 2 / ((n + 1.3) ** 2 + mu_eff)
    c_mu = min(1 - c_1, 2 * (mu_eff - 2 + 1 / mu_eff) / ((n + 2) ** 2 + mu_eff))
    alpha_neg = min(1 + c_1 / c_mu, 1 + 2 * mu_eff_neg / (mu_eff + 2),
                    (1 - c_1 - c_mu) / (n * c_mu))
    w = np.array([wp / w_prime[:mu].sum() if wp >= 0 else alpha_neg * wp / -w_prime[mu:].sum()
                  for wp in w_prime])
    chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
    return dict(mu=mu, w=w, mu_eff=mu_eff, c_sigma=c_sigma, d_sigma=d_sigma, c_c=c_c,
                c_1=c_1, c_mu=c_mu, chi_n=chi_n)


def test_constants_against_h16_and_pycma():
    k, s = h16_constants(10, 10), Strategy(10)
    for name, ours in (("mu_eff", s.mu_eff), ("c_sigma", s.c_sigma), ("d_sigma", s.d_sigma),
                       ("c_c", s.c_c), ("c_1", s.c_1), ("c_mu", s.c_mu), ("chi_n", s.chi_n)):
        assert ours == pytest.approx(k[name], rel=1e-12), name
    np.testing.assert_allclose(s.weights, k["w"], rtol=1e-12)
    # the values pycma 4.6 prints for n = 10 where it follows [H16] too
    assert s.mu_eff == pytest.approx(3.1672992814107017, rel=1e-12)
    assert s.c_c == pytest.approx(0.29499038303562225, rel=1e-12)
    assert s.c_1 == pytest.approx(0.015283824524751714, rel=1e-12)
    np.testing.assert_allclose(s.weights[:5], [0.456272646903, 0.270753097002, 0.162231117159,
                                               0.0852335471, 0.025509591836], atol=1e-11)


def h16_tell(m, sigma, C, p_sigma, p_c, generation, X, f, k):
    """One generation of [H16]'s algorithm summary (eqs. 41–47, 44), from the asked X."""
    n = m.size
    order = np.argsort(f)
    Y = (X[order] - m) / sigma                                  # y_{i:λ}
    y_w = k["w"][:k["mu"]] @ Y[:k["mu"]]                          # eq. 41
    m_new = m + sigma * y_w                                      # eq. 42, c_m = 1
    vals, vecs = np.linalg.eigh((C + C.T) / 2)
    C_inv_half = vecs @ np.diag(vals ** -0.5) @ vecs.T
    p_sigma = ((1 - k["c_sigma"]) * p_sigma
               + math.sqrt(k["c_sigma"] * (2 - k["c_sigma"]) * k["mu_eff"]) * C_inv_half @ y_w)  # eq. 43
    h_sigma = (np.linalg.norm(p_sigma) / math.sqrt(1 - (1 - k["c_sigma"]) ** (2 * generation))
               < (1.4 + 2 / (n + 1)) * k["chi_n"])
    p_c = ((1 - k["c_c"]) * p_c
           + h_sigma * math.sqrt(k["c_c"] * (2 - k["c_c"]) * k["mu_eff"]) * y_w)      # eq. 45
    w_circ = np.array([w if w >= 0 else w * n / np.sum((C_inv_half @ y) ** 2)
                       for w, y in zip(k["w"], Y)])                                  # eq. 46
    delta_h = (1 - h_sigma) * k["c_c"] * (2 - k["c_c"])
    C_new = ((1 + k["c_1"] * delta_h - k["c_1"] - k["c_mu"] * k["w"].sum()) * C
             + k["c_1"] * np.outer(p_c, p_c)
             + k["c_mu"] * sum(wc * np.outer(y, y) for wc, y in zip(w_circ, Y)))      # eq. 47
    sigma_new = sigma * math.exp(min(1, k["c_sigma"] / k["d_sigma"]
                                     * (np.linalg.norm(p_sigma) / k["chi_n"] - 1)))   # eq. 44
    return m_new, sigma_new, C_new, p_sigma, p_c, h_sigma


@pytest.mark.parametrize("stalled", [False, True])
def test_one_tell_against_h16(stalled):
    n = 5
    es = CMAES(np.ones(n), 0.7, seed=2)
    es.strategy.eigen_every = 1        # B, D fresh at every ask, as the equations assume
    f = ellipsoid
    k = h16_constants(n, es.popsize)
    for generation in range(1, 8):
        X = es.ask()
        if stalled and generation == 5:
            es.p_sigma = 5 * np.ones(n)  # a long p_σ: h_σ = 0, p_c stalls, δ(h_σ) > 0
        fx = np.array([f(x) for x in X])
        expected = h16_tell(es.mean.copy(), es.sigma, es.C.copy(), es.p_sigma.copy(),
                            es.p_c.copy(), generation, X, fx, k)
        es.tell(X, fx)
        for ours, ref, name in zip((es.mean, es.sigma, es.C, es.p_sigma, es.p_c), expected,
                                   ("mean", "sigma", "C", "p_sigma", "p_c")):
            np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-14, err_msg=name)
        if stalled and generation == 5:
            assert not expected[5]         # the test did reach h_σ = 0
    assert np.any(k["w"] < 0)              # the negative (active) weights took part


def test_invariants_after_each_tell():
    f = PROBLEMS["rotated ellipsoid"][0]
    es = CMAES(3 * np.ones(N), 1.0, seed=0)
    assert es.strategy.weights[:es.strategy.mu].sum() == pytest.approx(1.0)
    for _ in range(60):
        X = es.ask()
        es.tell(X, [f(x) for x in X])
        assert es.sigma > 0
        np.testing.assert_allclose(es.C, es.C.T, atol=1e-12 * np.abs(es.C).max())
        assert np.linalg.eigvalsh((es.C + es.C.T) / 2).min() > 0


def test_default_popsize_and_weights():
    for n in (2, 10, 4868):
        s = Strategy(n)
        assert s.popsize == 4 + math.floor(3 * math.log(n))
        assert s.mu == s.popsize // 2
        assert np.all(np.diff(s.weights) <= 0)          # sorted best first
        assert np.all(s.weights[s.mu:] <= 0)            # active CMA: the worse half is negative
        assert 1 <= s.mu_eff <= s.mu
    assert Strategy(4868).popsize == 29
    assert CMAES(np.zeros(3), 1.0, popsize=12).ask().shape == (12, 3)


def trajectory(es, generations=15):
    f = PROBLEMS["ellipsoid"][0]
    out = []
    for _ in range(generations):
        X = es.ask()
        es.tell(X, [f(x) for x in X])
        out.append((X, es.mean.copy(), es.sigma))
    return out


def test_same_seed_same_trajectory_and_other_seed_differs():
    a = trajectory(CMAES(np.ones(N), 0.5, seed=11))
    b = trajectory(CMAES(np.ones(N), 0.5, seed=11))
    c = trajectory(CMAES(np.ones(N), 0.5, seed=12))
    for (xa, ma, sa), (xb, mb, sb) in zip(a, b):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ma, mb)
        assert sa == sb
    assert not np.array_equal(a[-1][1], c[-1][1])


@pytest.mark.slow
def test_the_identity_before_the_first_eigendecomposition_is_skipped_bit_for_bit():
    n = 400                                       # eigen_every = 3
    skipped, multiplied = CMAES(np.ones(n), 0.5, seed=4), CMAES(np.ones(n), 0.5, seed=4)
    multiplied.B = np.eye(n)                      # B = I as a matrix: every product done
    every = skipped.strategy.eigen_every
    assert every > 1
    for generation in range(every + 3):
        X, X_multiplied = skipped.ask(), multiplied.ask()
        assert (skipped.B is None) == (generation < every)   # the first eigh, then as before
        np.testing.assert_array_equal(X, X_multiplied)
        fx = [rosenbrock(x) for x in X]
        skipped.tell(X, fx)
        multiplied.tell(X_multiplied, fx)
        for name in ("mean", "C", "p_sigma", "p_c"):
            np.testing.assert_array_equal(getattr(skipped, name), getattr(multiplied, name))
        assert skipped.sigma == multiplied.sigma


@pytest.mark.parametrize("mid_generation", [False, True])
def test_resume_from_saved_state_is_bit_identical(tmp_path, mid_generation):
    es = CMAES(np.ones(N), 0.5, seed=5, popsize=8)
    es.strategy.eigen_every = 3  # exercise the lazy eigendecomposition across the save
    trajectory(es, 10)
    if mid_generation:
        es.ask()
    np.savez(tmp_path / "es.npz", **cmaes_state(es))
    with np.load(tmp_path / "es.npz", allow_pickle=False) as data:
        loaded = cmaes_from_state(dict(data))
    loaded.strategy.eigen_every = 3
    json.dumps({k: v for k, v in cmaes_state(es).items() if not isinstance(v, np.ndarray)})
    if mid_generation:  # finish the generation that was asked before saving
        f = PROBLEMS["ellipsoid"][0]
        for opt in (es, loaded):
            X = opt.pending[0]
            opt.tell(X, [f(x) for x in X])
    for (xa, ma, sa), (xb, mb, sb) in zip(trajectory(es), trajectory(loaded)):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ma, mb)
        assert sa == sb


def test_criteria_can_be_switched_off():
    es = CMAES(np.zeros(2), 1e-13, seed=0, tolx=None, tolfun=None)
    for _ in range(5):
        X = es.ask()
        es.tell(X, np.zeros(len(X)))
    assert es.stop() == {}
    es.options["tolx"] = 1e-11
    assert "tolx" in es.stop()
    es.options["maxfevals"] = 10
    assert "maxfevals" in es.stop()


def test_bad_input():
    with pytest.raises(ValueError, match="sigma0"):
        CMAES(np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="sigma0"):
        CMAES(np.zeros(3), np.nan)
    with pytest.raises(ValueError, match="x0"):
        CMAES(np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="x0"):
        CMAES(np.array([0.0, np.inf]), 1.0)
    with pytest.raises(ValueError, match="popsize"):
        CMAES(np.zeros(3), 1.0, popsize=1)
    es = CMAES(np.zeros(3), 1.0, seed=0)
    with pytest.raises(ValueError, match="ask"):
        es.tell(np.zeros((es.popsize, 3)), np.zeros(es.popsize))
    X = es.ask()
    with pytest.raises(ValueError, match="shape"):
        es.tell(X[:-1], np.zeros(es.popsize - 1))
    with pytest.raises(ValueError, match="last ask"):
        es.tell(X + 1, np.zeros(es.popsize))
    with pytest.raises(ValueError, match="f must have shape"):
        es.tell(X, np.zeros(es.popsize + 1))
    f = np.zeros(es.popsize)
    f[[1, 3]] = [np.nan, np.inf]
    with pytest.raises(ValueError, match=r"\[1, 3\]"):
        es.tell(X, f)
