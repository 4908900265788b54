"""Exercise 12 — keeping θ*, and the sign of CMA-ES's fitness.

During the DRL phase every episode is played with *perturbed* head
parameters θ̃_a = θ_a + σ ξ; θ* are the parameters of the episode with the
highest **undiscounted** return so far, and the switch restores them
([dB20] sec. 4.4). Task, in two functions:

``keep_theta_star(best_return, best_params, rewards, theta_tilde)`` — after
an episode with rewards (T,) played with the dict ``theta_tilde``: its
return is G = Σ_t r_t (no γ). If G > best_return, return (G, a **copy** of
theta_tilde: the learner changes its arrays in place afterwards); otherwise
return (best_return, best_params) unchanged. Tie rule: an episode that only
*equals* the best keeps the earlier θ* (strictly greater replaces).
The first call has best_return = −inf and best_params = None.

``cmaes_fitness(returns)`` — CMA-ES *minimises*; a candidate scored by K
rollouts with undiscounted returns (K,) gets the value
f = −(1/K) Σ_k G_k  (a float): a higher mean return is a smaller f.

Run ``python ex12_keep_theta_star.py`` to check against the rules written out in
``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import math
import sys

import numpy as np

from checking import assert_close, run_check


def keep_theta_star(best_return, best_params, rewards, theta_tilde):
    # ---- your code here: return best_return, best_params ----
    raise NotImplementedError


def cmaes_fitness(returns):
    # ---- your code here ----
    raise NotImplementedError


def episodes(rng):
    """Rewards of a run of episodes, each with the index of the episode that holds θ*
    after it. Episode 2's early rewards beat episode 1 when discounted (γ = 0.99) but not
    undiscounted; episode 3 ties the best (it must not replace it); episode 5 wins late."""
    long_late = np.r_[np.zeros(199), 10.0]           # G = 10, discounted ≈ 1.35
    short_early = np.r_[9.0, np.zeros(9)]            # G = 9,  discounted = 9
    return [(rng.normal(-5, 1, 50), 0), (long_late, 1), (short_early, 1),
            (long_late[::-1].copy(), 1),             # G = 10 again: a tie, θ* stays episode 1
            (rng.normal(-1, 0.1, 30), 1), (np.r_[np.full(99, 0.1), 1.5], 5)]


def check(keep=keep_theta_star, fitness=cmaes_fitness) -> bool:
    def compare():
        rng = np.random.default_rng(12)
        best_return, best_params, kept = -math.inf, None, []
        run = episodes(rng)
        returns = [sum(float(r) for r in rewards) for rewards, _ in run]   # G = Σ_t r_t
        theta_tilde = {"W0": rng.standard_normal((3, 2)), "b0": rng.standard_normal(2)}
        for i, (rewards, holder) in enumerate(run):
            theta_tilde = {k: v + 0.1 * rng.standard_normal(v.shape) for k, v in theta_tilde.items()}
            kept.append({k: v.copy() for k, v in theta_tilde.items()})
            best_return, best_params = keep(best_return, best_params, rewards, theta_tilde)
            for v in theta_tilde.values():
                v += 100.0      # the learner goes on changing the arrays it played with
            assert_close(best_return, returns[holder], f"best return after episode {i}")
            assert isinstance(best_params, dict) and list(best_params) == list(kept[holder]), \
                f"θ* after episode {i}: a dict with the keys of θ̃"
            for k in kept[holder]:
                assert_close(best_params[k], kept[holder][k],
                             f"θ*[{k!r}] after episode {i} (episode {holder}'s θ̃, copied)")
        for K in (1, 3, 8):
            returns = rng.normal(-2, 3, K)
            assert_close(fitness(returns), -(sum(returns) / K), f"fitness of {K} returns")
            better = returns + 1.0
            assert fitness(better) < fitness(returns), "a higher return must be a smaller fitness"
    return run_check("θ* and the fitness sign", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
