"""ex05: loss = −mean Q(o, π(o)) and ∂loss/∂θ_π, through the critic's input gradient."""

import numpy as np


def _loss_and_grads(actor, critic, actor_params, critic_params, obs, scale, action_part):
    actions, actor_cache = actor.forward(actor_params, obs)
    q, critic_cache = critic.forward(critic_params, np.hstack([obs, actions]))   # (B, 1)
    batch, n_obs = obs.shape
    dq = np.full_like(q, scale / batch)                      # ∂loss/∂Q for loss = scale·mean Q
    _, dx = critic.backward(critic_params, critic_cache, dq)  # (B, n_obs + n_act)
    da = dx[:, n_obs:] if action_part else dx[:, :actions.shape[1]]
    grads, _ = actor.backward(actor_params, actor_cache, da)
    return scale * float(q.mean()), grads


def actor_gradient(actor, critic, actor_params, critic_params, obs):
    return _loss_and_grads(actor, critic, actor_params, critic_params, obs, -1.0, True)


def _ascends(actor, critic, ap, cp, obs):
    return _loss_and_grads(actor, critic, ap, cp, obs, 1.0, True)


def _obs_part_of_the_input_gradient(actor, critic, ap, cp, obs):
    return _loss_and_grads(actor, critic, ap, cp, obs, -1.0, False)


def _sum_not_mean(actor, critic, ap, cp, obs):
    loss, grads = actor_gradient(actor, critic, ap, cp, obs)
    return loss, {k: g * len(obs) for k, g in grads.items()}


def _loss_sign_only(actor, critic, ap, cp, obs):
    loss, grads = actor_gradient(actor, critic, ap, cp, obs)
    return -loss, grads


SOLUTION = (actor_gradient,)

WRONG = {
    "gradient ascent sign (+mean Q)": (_ascends,),
    "the observation part of ∂Q/∂(o, a)": (_obs_part_of_the_input_gradient,),
    "sum over the batch instead of the mean (1/B forgotten)": (_sum_not_mean,),
    "the loss's sign flipped": (_loss_sign_only,),
}
