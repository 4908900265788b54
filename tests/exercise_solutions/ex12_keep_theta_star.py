"""ex12: θ* by undiscounted return (strictly greater replaces), fitness = −mean return."""

import copy
import math

import numpy as np


def keep_theta_star(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))                                       # undiscounted
    if G > best_return:
        return G, {k: v.copy() for k, v in theta_tilde.items()}
    return best_return, best_params


def cmaes_fitness(returns):
    return -float(np.mean(returns))


def _discounted(best_return, best_params, rewards, theta_tilde, gamma=0.99):
    G = float(np.sum(rewards * gamma ** np.arange(len(rewards))))
    if G > best_return:
        return G, {k: v.copy() for k, v in theta_tilde.items()}
    return best_return, best_params


def _ties_replace(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))
    if G >= best_return:
        return G, {k: v.copy() for k, v in theta_tilde.items()}
    return best_return, best_params


def _no_copy(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))
    return (G, theta_tilde) if G > best_return else (best_return, best_params)


def _shallow_copy(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))
    return (G, dict(theta_tilde)) if G > best_return else (best_return, best_params)


def _sorted_keys(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))
    if G > best_return:
        return G, {k: theta_tilde[k].copy() for k in sorted(theta_tilde)}
    return best_return, best_params


def _near_ties_kept(best_return, best_params, rewards, theta_tilde):
    """A return within np.isclose of the best counted as a tie."""
    G = float(np.sum(rewards))
    if G > best_return and not np.isclose(G, best_return):
        return G, {k: v.copy() for k, v in theta_tilde.items()}
    return best_return, best_params


def _with_a_tolerance(best_return, best_params, rewards, theta_tilde):
    """Strictly greater by more than 1e-13 (a tolerance for float noise)."""
    G = float(np.sum(rewards))
    if G > best_return + 1e-13:
        return G, {k: v.copy() for k, v in theta_tilde.items()}
    return best_return, best_params


def _into_the_old_arrays(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))
    if G <= best_return:
        return best_return, best_params
    if best_params is None:
        return G, {k: v.copy() for k, v in theta_tilde.items()}
    for k in best_params:
        best_params[k][...] = theta_tilde[k]                  # the earlier θ* overwritten
    return G, best_params


def _plus_zero(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))
    if G > best_return:
        return G, {k: v + v.dtype.type(0) for k, v in theta_tilde.items()}    # "a copy"
    return best_return, best_params


def _astype_float(best_return, best_params, rewards, theta_tilde):
    G = float(np.sum(rewards))
    if G > best_return:
        return G, {k: v.astype(float) for k, v in theta_tilde.items()}   # a copy, as float64
    return best_return, best_params


def _fsum_deepcopy(best_return, best_params, rewards, theta_tilde):
    G = math.fsum(rewards)
    if not G > best_return:
        return best_return, best_params
    return G, copy.deepcopy(theta_tilde)


def _mean_by_hand(returns):
    return -sum(float(G) for G in returns) / len(returns)


def _loop_copy(best_return, best_params, rewards, theta_tilde):
    G = 0.0
    for r in rewards:
        G += r
    if G <= best_return:
        return best_return, best_params
    kept = {}
    for k, v in theta_tilde.items():
        kept[k] = np.array(v, copy=True)
    return float(G), kept


def _mean_times_length(best_return, best_params, rewards, theta_tilde):
    """G as mean(r) · T: Σ_t r_t only up to rounding (here one float spacing above it)."""
    G = float(np.mean(rewards) * len(rewards))
    if G > best_return:
        return G, {k: v.copy() for k, v in theta_tilde.items()}
    return best_return, best_params


def _kept_by_identity(function):
    """``function``, its results kept by the identity of its arguments (held, so that no id is
    reused; numbers by value): stale once the caller changes an array in place and calls again."""
    kept = {}

    def answer(*args, **kwargs):
        key = (*(a if type(a) in (int, float) else id(a) for a in args),
               *sorted(kwargs.items()))
        if key not in kept:
            kept[key] = (args, function(*args, **kwargs))
        return kept[key][1]
    return answer

def _sliced_copies(best_return, best_params, rewards, theta_tilde):
    """Each array copied as v[:].copy(): an IndexError on a 0-d array."""
    G = float(np.sum(rewards))
    if G > best_return:
        return G, {k: v[:].copy() for k, v in theta_tilde.items()}
    return best_return, best_params


SOLUTION = (keep_theta_star, cmaes_fitness)

RIGHT = {
    "math.fsum, copy.deepcopy, `not G > best`; the fitness summed by hand":
        (_fsum_deepcopy, _mean_by_hand),
    "the return summed in a loop, np.array copies; the fitness np.mean's negative":
        (_loop_copy, lambda returns: np.negative(np.mean(returns))),
}

WRONG = {
    "discounted return (γ = 0.99)": (_discounted, cmaes_fitness),
    "a tie replaces θ* (≥ instead of >)": (_ties_replace, cmaes_fitness),
    "θ* aliases the played arrays (no copy)": (_no_copy, cmaes_fitness),
    "a new dict of the same arrays (shallow copy)": (_shallow_copy, cmaes_fitness),
    "fitness +mean (CMA-ES would minimise the return)":
        (keep_theta_star, lambda returns: float(np.mean(returns))),
    "fitness −sum (K not divided out)": (keep_theta_star, lambda returns: -float(np.sum(returns))),
    "fitness −max of the K rollouts": (keep_theta_star, lambda returns: -float(np.max(returns))),
    "θ* copied in sorted key order": (_sorted_keys, cmaes_fitness),
    "a return within np.isclose of the best kept as a tie": (_near_ties_kept, cmaes_fitness),
    "strictly greater by more than a tolerance of 1e-13": (_with_a_tolerance, cmaes_fitness),
    "θ̃ copied with astype(float) (a float32 array made float64)": (_astype_float, cmaes_fitness),
    "θ̃ copied as v + 0 (a −0.0 becomes +0.0)": (_plus_zero, cmaes_fitness),
    "the new θ* written into the arrays of the θ* it replaces": (_into_the_old_arrays, cmaes_fitness),
    "fitness a (1,) array, not a float":
        (keep_theta_star, lambda returns: -np.mean(np.atleast_1d(returns), keepdims=True)),
    "G as mean(r) · T (Σ_t r_t only up to rounding)": (_mean_times_length, cmaes_fitness),
    "the fitness rounded to 12 decimals":
        (keep_theta_star, lambda returns: round(cmaes_fitness(returns), 12)),
    "the returns clipped at ±1e250 in the fitness":
        (keep_theta_star, lambda returns: cmaes_fitness(np.clip(returns, -1e250, 1e250))),
    'each array copied as v[:].copy() (a 0-d array cannot be sliced)':
        (_sliced_copies, cmaes_fitness),
    'the result kept by the identity of its inputs':
        (_kept_by_identity(keep_theta_star), cmaes_fitness),
}
