"""Exercise 12 — keeping θ*, and the sign of CMA-ES's fitness.

During the DRL phase every episode is played with *perturbed* head
parameters θ̃_a = θ_a + σ ξ; θ* are the parameters of the episode with the
highest **undiscounted** return so far, and the switch restores them
([dB20] sec. 4.4). Task, in two functions:

``keep_theta_star(best_return, best_params, rewards, theta_tilde)`` — after
an episode with rewards (T,) played with the dict ``theta_tilde``: its
return is G = Σ_t r_t (no γ, a sum, not T · mean(r), which rounds
differently; every G is finite). If G > best_return, return (G, a **copy**
of theta_tilde, each array as it is, dtype and shape too, a 0-d array (a
scalar parameter) as a 0-d array: the learner changes its
arrays in place afterwards); otherwise return (best_return, best_params)
unchanged. Tie rule: an episode that only *equals* the best keeps the
earlier θ* (strictly greater replaces). The first call has best_return =
−inf and best_params = None.

``cmaes_fitness(returns)`` — CMA-ES *minimises*; a candidate scored by K
rollouts with undiscounted returns (K,) gets the value
f = −(1/K) Σ_k G_k  (a float, as it comes: no rounding, no clipping; the
returns may be 1e-20 or 1e300): a higher mean return is a smaller f.

Run ``python ex12_keep_theta_star.py`` to check against the rules written out
in ``checks/ex12_keep_theta_star.py`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def keep_theta_star(best_return, best_params, rewards, theta_tilde):
    # ---- your code here: return best_return, best_params ----
    raise NotImplementedError


def cmaes_fitness(returns):
    # ---- your code here ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex12_keep_theta_star.py

    sys.exit(self_check("ex12_keep_theta_star", keep_theta_star, cmaes_fitness))
