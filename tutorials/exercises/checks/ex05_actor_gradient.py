"""The check of ex05: the loss against its definition, the gradients against central
finite differences of it."""

import numpy as np

from checking import assert_close, assert_close_fd, numeric_gradient

NAME = "actor gradient through the critic"
FUNCTIONS = ("actor_gradient",)
SEED = 4
CASES = ((2, 4), (3, 1))                        # (n_obs, n_act)


def compare(actor_gradient, seed=SEED, cases=CASES):
    from mini_drlcma.mlp import MLP   # the networks (not the answer); no package: one FAIL line

    rng = np.random.default_rng(seed)
    for n_obs, n_act in cases:
        actor = MLP([n_obs, 8, n_act], "tanh", True, "tanh")
        critic = MLP([n_obs + n_act, 8, 1], "tanh", True, "identity")
        ap, cp = actor.init(rng), critic.init(rng)
        obs = rng.standard_normal((10, n_obs))

        def loss():  # −mean Q(o, π(o)), by two forward passes
            a = actor.forward(ap, obs)[0]
            return -float(critic.forward(cp, np.hstack([obs, a]))[0].mean())
        mine, grads = actor_gradient(actor, critic, ap, cp, obs)
        assert_close(mine, loss(), "loss")
        for k in ap:
            assert_close_fd(grads[k], numeric_gradient(loss, ap[k]), k)
