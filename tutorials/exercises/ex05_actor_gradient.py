"""Exercise 5 — the deterministic policy gradient through the critic.

Task: with loss = −mean over the batch of Q(o, π(o)), return
(loss, grads) where grads are ∂loss/∂θ_π keyed like ``actor_params``.
Use ``critic.backward`` to get ∂Q/∂(o, a) — the critic's *input* gradient —
and backpropagate its action part through the actor with ``actor.backward``.
The critic takes ``np.hstack([obs, actions])``; obs is (B, n_obs).

Run ``python ex05_actor_gradient.py`` to check the loss against its definition and
the gradients against central finite differences of it (exit code 0 on PASS,
1 on FAIL).
"""

import sys

import numpy as np

from checking import assert_close, assert_close_fd, numeric_gradient, run_check


def actor_gradient(actor, critic, actor_params, critic_params, obs):
    # ---- your code here: return loss, grads ----
    raise NotImplementedError


def check(fn=actor_gradient) -> bool:
    def compare():
        from mini_drlcma.mlp import MLP   # the networks (not the answer); no package: one FAIL line

        rng = np.random.default_rng(4)
        for n_obs, n_act in ((2, 4), (3, 1)):
            actor = MLP([n_obs, 8, n_act], "tanh", True, "tanh")
            critic = MLP([n_obs + n_act, 8, 1], "tanh", True, "identity")
            ap, cp = actor.init(rng), critic.init(rng)
            obs = rng.standard_normal((10, n_obs))

            def loss():  # −mean Q(o, π(o)), by two forward passes
                a = actor.forward(ap, obs)[0]
                return -float(critic.forward(cp, np.hstack([obs, a]))[0].mean())
            mine, grads = fn(actor, critic, ap, cp, obs)
            assert_close(mine, loss(), "loss")
            for k in ap:
                assert_close_fd(grads[k], numeric_gradient(loss, ap[k]), k)
    return run_check("actor gradient through the critic", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
