"""CMA-ES: convergence on known optima, invariants, determinism, exact resume, bad input."""

import json
import math

import numpy as np
import pytest

from mini_drlcma.cmaes import CMAES, Strategy, fmin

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


@pytest.mark.parametrize("name", PROBLEMS)
def test_converges_to_known_optimum(name):
    f, x_opt = PROBLEMS[name]
    x0 = np.zeros(N) if name == "rosenbrock" else 3 * np.ones(N)
    es = fmin(f, x0, 0.5, seed=3, ftarget=1e-8, maxfevals=30_000, tolfun=None, tolx=None)
    assert es.best_f < 1e-8
    assert np.abs(es.best_x - x_opt).max() < 1e-3
    assert es.stop() == {"ftarget": 1e-8}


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


@pytest.mark.parametrize("mid_generation", [False, True])
def test_resume_from_state_dict_is_bit_identical(tmp_path, mid_generation):
    es = CMAES(np.ones(N), 0.5, seed=5, popsize=8)
    es.strategy.eigen_every = 3  # exercise the lazy eigendecomposition across the save
    trajectory(es, 10)
    if mid_generation:
        es.ask()
    np.savez(tmp_path / "es.npz", **es.state_dict())
    with np.load(tmp_path / "es.npz", allow_pickle=False) as data:
        loaded = CMAES.from_state_dict(dict(data))
    loaded.strategy.eigen_every = 3
    json.dumps({k: v for k, v in es.state_dict().items() if not isinstance(v, np.ndarray)})
    if mid_generation:  # finish the generation that was asked before saving
        f = PROBLEMS["ellipsoid"][0]
        for opt in (es, loaded):
            X = opt._asked[0]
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
