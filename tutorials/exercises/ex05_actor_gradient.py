"""Exercise 5 — the deterministic policy gradient through the critic.

Task: with loss = −mean over the batch of Q(o, π(o)), return
(loss, grads) where grads are ∂loss/∂θ_π keyed like ``actor_params``.
Use ``critic.backward`` to get ∂Q/∂(o, a) — the critic's *input* gradient —
and backpropagate its action part through the actor with ``actor.backward``.
The critic takes ``np.hstack([obs, actions])``; obs is (B, n_obs).

Run ``python ex05_actor_gradient.py`` to check against ``mini_drlcma.ddpg.actor_gradient``.
"""

import numpy as np

from checking import assert_close, run_check


def actor_gradient(actor, critic, actor_params, critic_params, obs):
    # ---- your code here: return loss, grads ----
    raise NotImplementedError


def check(fn=actor_gradient) -> bool:
    from mini_drlcma import ddpg
    from mini_drlcma.mlp import MLP

    def compare():
        rng = np.random.default_rng(4)
        for n_obs, n_act in ((2, 4), (3, 1)):
            actor = MLP([n_obs, 8, n_act], "tanh", True, "tanh")
            critic = MLP([n_obs + n_act, 8, 1], "tanh", True, "identity")
            ap, cp = actor.init(rng), critic.init(rng)
            obs = rng.standard_normal((10, n_obs))
            loss, grads = fn(actor, critic, ap, cp, obs)
            ref_loss, ref_grads = ddpg.actor_gradient(actor, critic, ap, cp, obs)
            assert_close(loss, ref_loss, "loss")
            for k in ap:
                assert_close(grads[k], ref_grads[k], k)
    return run_check("actor gradient through the critic", compare)


if __name__ == "__main__":
    check()
