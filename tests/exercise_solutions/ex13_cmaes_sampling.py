"""ex13: [H16] eqs. 38–40, y = B D z, x = m + σ y."""

import numpy as np


def sample_population(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((lam, mean.size))                       # eq. 38
    Y = (Z * D) @ B.T                                               # eq. 39: rows B D z_k
    return Y, mean + sigma * Y                                      # eq. 40


def _with(direction):
    def sample(mean, sigma, B, D, lam, rng):
        Y = direction(rng.standard_normal((lam, mean.size)), B, D)
        return Y, mean + sigma * Y
    return sample


def _sigma_forgotten(mean, sigma, B, D, lam, rng):
    Y, _ = sample_population(mean, sigma, B, D, lam, rng)
    return Y, mean + Y


def _transposed_draw(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((mean.size, lam)).T
    Y = (Z * D) @ B.T
    return Y, mean + sigma * Y


def _cholesky(mean, sigma, B, D, lam, rng):
    """y = L z with C = L Lᵀ: the right distribution, other numbers than B D z."""
    L = np.linalg.cholesky(B @ np.diag(D ** 2) @ B.T)
    Y = rng.standard_normal((lam, mean.size)) @ L.T
    return Y, mean + sigma * Y


def _sigma_in_Y(mean, sigma, B, D, lam, rng):
    Y, X = sample_population(mean, sigma, B, D, lam, rng)
    return sigma * Y, X


def _float32_draw(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((lam, mean.size), dtype=np.float32)
    Y = (Z * D) @ B.T
    return Y, mean + sigma * Y


def _even_draw(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((lam + lam % 2, len(mean)))[:lam]     # an even count, one row unused
    Y = (Z * D) @ B.T
    return Y, mean + sigma * Y


def _einsum(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((lam, mean.size))
    Y = np.einsum("ij,kj->ki", B * D, Z)                            # (B D) z_k for each k
    return Y, mean[None, :] + sigma * Y


def _one_candidate_at_a_time(mean, sigma, B, D, lam, rng):
    """λ draws of n numbers: the same stream as one (λ, n) draw, row by row."""
    Y = np.stack([B @ (D * rng.standard_normal(mean.size)) for _ in range(lam)])
    X = np.array([mean + sigma * y for y in Y])
    return Y, X


_KEPT = {}


def _buffers_kept(mean, sigma, B, D, lam, rng):
    """Y and X written into buffers kept between calls ("no allocation per generation")."""
    Y, X = _KEPT.setdefault((lam, mean.size), (np.empty((lam, mean.size)),
                                               np.empty((lam, mean.size))))
    Y[...], X[...] = sample_population(mean, sigma, B, D, lam, rng)
    return Y, X


def _squeezed(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((lam, mean.size)).squeeze()             # λ = 1 or n = 1: an axis lost
    Y = (Z * D) @ B.T if Z.ndim == 2 else Z * D * np.diag(B) if mean.size == 1 else B @ (D * Z)
    return Y, mean + sigma * Y


def _two_buffers_in_turn(mean, sigma, B, D, lam, rng):
    turn = _KEPT.setdefault("turn", [0])
    turn[0] += 1
    Y, X = _KEPT.setdefault((lam, mean.size, turn[0] % 2), (np.empty((lam, mean.size)),
                                                            np.empty((lam, mean.size))))
    Y[...], X[...] = sample_population(mean, sigma, B, D, lam, rng)
    return Y, X


def _pool_of(size, function):
    """``function``'s arrays written into one of ``size`` buffers each, used in turn: the call
    ``size`` later overwrites what this one returned."""
    pools, turn = {}, [0]

    def answer(*args):
        turn[0] += 1
        fresh = function(*args)
        out = []
        for i, a in enumerate(fresh if isinstance(fresh, tuple) else (fresh,)):
            pool = pools.setdefault((i, a.shape), [np.empty(a.shape) for _ in range(size)])
            buffer = pool[turn[0] % size]
            buffer[...] = a
            out.append(buffer)
        return tuple(out) if isinstance(fresh, tuple) else out[0]
    return answer


SOLUTION = (sample_population,)

RIGHT = {
    "einsum with the columns of B scaled by D": (_einsum,),
    "λ draws of standard_normal(n), B @ (D * z) candidate by candidate":
        (_one_candidate_at_a_time,),
}

WRONG = {
    "Bᵀ instead of B (rows z D B)": (_with(lambda Z, B, D: (Z * D) @ B),),
    "D B z (rotate, then scale)": (_with(lambda Z, B, D: (Z @ B.T) * D),),
    "D² instead of D (a sample of N(0, C²))": (_with(lambda Z, B, D: (Z * D ** 2) @ B.T),),
    "σ forgotten in x": (_sigma_forgotten,),
    "Z drawn as (n, λ) and transposed": (_transposed_draw,),
    "y = L z with the Cholesky factor of C": (_cholesky,),
    "sqrt(D): D taken as the eigenvalues": (_with(lambda Z, B, D: (Z * np.sqrt(D)) @ B.T),),
    "Y returned already multiplied by σ": (_sigma_in_Y,),
    "Z drawn in float32": (_float32_draw,),
    "Z drawn for an even λ (λ + λ % 2 rows), the first λ kept": (_even_draw,),
    "Y and X written into buffers kept between calls": (_buffers_kept,),
    "Z squeezed (λ = 1 or n = 1 loses an axis)": (_squeezed,),
    "Y and X written into two buffers used in turn": (_two_buffers_in_turn,),
    'Y and X written into a pool of 20 buffer pairs, used in turn':
        (_pool_of(20, sample_population),),
}
