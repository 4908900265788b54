"""Exercise 5 — the deterministic policy gradient through the critic.

Task: with loss = −mean over the batch of Q(o, π(o)), return
(loss, grads): the loss a number (a float, not an array of shape (1,)),
grads are ∂loss/∂θ_π keyed like ``actor_params``.
Use ``critic.backward`` to get ∂Q/∂(o, a) — the critic's *input* gradient —
and backpropagate its action part through the actor with ``actor.backward``
(one critic.forward for each critic.backward: not finite differences of the
critic). The loss and gradients as they come (Q may be 1e300 or 1e-300: no
clipping, no small values flushed to 0), for a batch of one observation too.
The critic takes ``np.hstack([obs, actions])``, the actor's actions as they
are (an actor without tanh gives actions beyond [−1, 1]: no clipping); obs
is (B, n_obs).

Run ``python ex05_actor_gradient.py`` to check the loss against its definition
and the gradients against central finite differences of it (exit code 0 on
PASS, 1 on FAIL).
"""

import sys

import numpy as np


def actor_gradient(actor, critic, actor_params, critic_params, obs):
    # ---- your code here: return loss, grads ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex05_actor_gradient.py

    sys.exit(self_check("ex05_actor_gradient", actor_gradient))
