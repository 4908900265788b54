"""The check of ex05: the loss (a number) against its definition, the gradients against
central finite differences of it and, to rtol 1e-9, against the chain rule written out, and
backpropagated as the task asks (the check counts the answer's calls of critic.backward and
actor.backward, and of critic.forward: one forward pass per backward pass, not the many of
finite differences), also for an actor without tanh (its
actions beyond [−1, 1], not clipped); and, Q scaled by 1e-300 and by 1e300
(the critic's last layer so scaled), the loss and gradients scaled alike (no clipping, no
small values flushed to 0)."""

import numpy as np

from checking import (assert_close, assert_close_fd, call_keeping_inputs, numeric_gradient,
                      off_by_a_factor)

NAME = "actor gradient through the critic"
FUNCTIONS = ("actor_gradient",)
SEED = 4
CASES = ((2, 4), (3, 1), (2, 3, 4), (1, 3), (2, 2, 1),   # (n_obs, n_act[, batch: 10 if not
         (2, 3, 6, "identity"))        # given[, the actor's output: tanh if not given]]); an
SCALES = (1e-300, 1e300)               # actor without tanh, actions beyond [−1, 1]; Q × each,
#                                        in the first case


def count_backward(network, calls: dict, name: str):
    """``network``, its backward passes counted in ``calls[name]``, its forward passes in
    ``calls[name + " forward"]``."""
    for method, key in (("backward", name), ("forward", name + " forward")):
        setattr(network, method, counted(getattr(network, method), calls, key))
    return network


def counted(method, calls: dict, key: str):
    """``method``, its calls counted in ``calls[key]``."""
    def count(*args, **kwargs):
        calls[key] = calls.get(key, 0) + 1
        return method(*args, **kwargs)
    return count


def networks(rng, n_obs, n_act, calls, out="tanh"):
    """(actor, critic, their parameters), the backward passes counted in ``calls``; the
    actor's output layer ``out`` (an "identity" one × 5: actions beyond [−1, 1])."""
    from mini_drlcma.mlp import MLP   # the networks (not the answer); no package: one FAIL line

    actor = count_backward(MLP([n_obs, 8, n_act], "tanh", True, out), calls, "actor")
    critic = count_backward(MLP([n_obs + n_act, 8, 1], "tanh", True, "identity"), calls,
                            "critic")
    ap, cp = actor.init(rng), critic.init(rng)
    if out == "identity":
        ap = {k: v * 5.0 if k == "W1" else v for k, v in ap.items()}
    return actor, critic, ap, cp


def backpropagated(actor, critic, actor_params, critic_params, obs) -> dict:
    """∂loss/∂θ_π by the chain rule: ∂loss/∂Q = −1/B per sample, through critic.backward to
    the critic's action inputs, through actor.backward to θ_π."""
    actions, actor_cache = actor.forward(actor_params, obs)
    q, critic_cache = critic.forward(critic_params, np.hstack([obs, actions]))
    _, d_input = critic.backward(critic_params, critic_cache, np.full_like(q, -1.0 / len(obs)))
    return actor.backward(actor_params, actor_cache, d_input[:, obs.shape[1]:])[0]


def known_factors(batch, n_act) -> dict:
    """The factors that typical mistakes put on the loss or a gradient: what each means."""
    return {-1: "the sign, loss = −mean Q", batch: "the batch's sum, not its mean",
            -batch: "the sign, and the batch's sum for its mean",
            1 / n_act: "a mean over the action's components too"}


def compare(actor_gradient, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for n_obs, n_act, *given in cases:
        batch, out = (given + [10, "tanh"][len(given):])[:2]          # the defaults
        calls = {"critic": 0, "actor": 0, "critic forward": 0}
        actor, critic, ap, cp = networks(rng, n_obs, n_act, calls, out)
        obs = rng.standard_normal((batch, n_obs))

        def loss():  # −mean Q(o, π(o)), by two forward passes
            a = actor.forward(ap, obs)[0]
            return -float(critic.forward(cp, np.hstack([obs, a]))[0].mean())
        mine, grads = call_keeping_inputs(actor_gradient, (actor, critic, ap, cp, obs),
                                          "actor critic actor_params critic_params obs",
                                          changes=("actor", "critic"))
        assert calls["critic"] and calls["actor"], (
            f"the gradients were not backpropagated (critic.backward called {calls['critic']} "
            f"times, actor.backward {calls['actor']}): the task asks for ∂Q/∂a from "
            "critic.backward, carried through the actor by actor.backward")
        forward = calls["critic forward"]
        assert forward <= calls["critic"] + 1, (
            f"critic.forward was called {forward} times, critic.backward {calls['critic']}: "
            "∂Q/∂a comes from critic.backward (one forward pass for it), not from finite "
            "differences of the critic")
        assert np.ndim(mine) == 0, (
            f"the loss has shape {np.shape(mine)}: return it as a number (a float or a 0-d "
            "array), the mean over the batch of the critic's (B, 1) output")
        known = known_factors(len(obs), n_act)
        linear = " (an actor without tanh: its actions, beyond [−1, 1], as they are)" \
            if out == "identity" else ""
        assert_close(mine, loss(), "loss" + linear + off_by_a_factor(mine, loss(), known))
        numeric = {k: numeric_gradient(loss, ap[k]) for k in ap}
        for k in ap:
            assert_close_fd(grads[k], numeric[k],
                            k + linear + off_by_a_factor(grads[k], numeric[k], known))
        for k, exact in backpropagated(actor, critic, ap, cp, obs).items():
            assert_close(grads[k], exact, f"{k}{linear}, against the chain rule through the "
                                          "networks' own backward passes (rtol 1e-9: the mean "
                                          "over exactly B, nothing added)")
        for scale in SCALES if (n_obs, n_act, *given) == cases[0] else ():
            scaled = dict(cp, W1=cp["W1"] * scale, b1=cp["b1"] * scale)      # Q × scale
            mine, grads = call_keeping_inputs(actor_gradient, (actor, critic, ap, scaled, obs),
                                              "actor critic actor_params critic_params obs",
                                              changes=("actor", "critic"))
            why = f" (Q × {scale:g}: no clipping, no small values flushed to 0)"
            assert_close(mine / scale, loss(), "loss" + why)
            for k in ap:
                assert_close_fd(grads[k] / scale, numeric[k], k + why)
