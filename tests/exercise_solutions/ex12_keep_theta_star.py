"""ex12: θ* by undiscounted return (strictly greater replaces), fitness = −mean return."""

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


SOLUTION = (keep_theta_star, cmaes_fitness)

WRONG = {
    "discounted return (γ = 0.99)": (_discounted, cmaes_fitness),
    "a tie replaces θ* (≥ instead of >)": (_ties_replace, cmaes_fitness),
    "θ* aliases the played arrays (no copy)": (_no_copy, cmaes_fitness),
    "a new dict of the same arrays (shallow copy)": (_shallow_copy, cmaes_fitness),
    "fitness +mean (CMA-ES would minimise the return)":
        (keep_theta_star, lambda returns: float(np.mean(returns))),
    "fitness −sum (K not divided out)": (keep_theta_star, lambda returns: -float(np.sum(returns))),
    "fitness −max of the K rollouts": (keep_theta_star, lambda returns: -float(np.max(returns))),
}
