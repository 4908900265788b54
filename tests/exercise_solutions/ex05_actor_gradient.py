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


def _batch_of_ten(actor, critic, ap, cp, obs):
    """1/B with B taken as 10, the size of a batch in the examples."""
    loss, grads = actor_gradient(actor, critic, ap, cp, obs)
    return loss, {k: g * len(obs) / 10 for k, g in grads.items()}


def _sum_not_mean(actor, critic, ap, cp, obs):
    loss, grads = actor_gradient(actor, critic, ap, cp, obs)
    return loss, {k: g * len(obs) for k, g in grads.items()}


def _loss_sign_only(actor, critic, ap, cp, obs):
    loss, grads = actor_gradient(actor, critic, ap, cp, obs)
    return -loss, grads


def _loss(actor, critic, ap, cp, obs):
    return -float(critic.predict(cp, np.hstack([obs, actor.predict(ap, obs)])).mean())


def _finite_differences(actor, critic, ap, cp, obs, central=True, step=1e-6):
    """No backprop: each parameter nudged in place (and put back), the loss read twice."""
    base, grads = _loss(actor, critic, ap, cp, obs), {}
    for key, v in ap.items():
        grads[key] = np.zeros_like(v)
        for i in np.ndindex(v.shape):
            keep = v[i]
            v[i] = keep + step
            up = _loss(actor, critic, ap, cp, obs)
            v[i] = keep - step if central else keep
            down = _loss(actor, critic, ap, cp, obs)
            v[i] = keep
            grads[key][i] = (up - down) / (2 * step if central else step)
    return base, grads


def _unit_dq_then_scaled(actor, critic, ap, cp, obs):
    actions, actor_cache = actor.forward(ap, obs)
    q, critic_cache = critic.forward(cp, np.hstack([obs, actions]))
    _, dx = critic.backward(cp, critic_cache, np.ones_like(q))       # ∂Q/∂(o, a) per sample
    grads, _ = actor.backward(ap, actor_cache, dx[:, -actor.out_size:])
    return -float(q.sum()) / len(obs), {k: -g / len(obs) for k, g in grads.items()}


def _sample_by_sample(actor, critic, ap, cp, obs):
    total, loss = {k: np.zeros_like(v) for k, v in ap.items()}, 0.0
    for o in obs:
        one, grads = actor_gradient(actor, critic, ap, cp, o[None, :])   # −Q(o, π(o)) alone
        loss += one / len(obs)
        for k in total:
            total[k] += grads[k] / len(obs)
    return loss, total


def _mean_over_the_action_too(actor, critic, ap, cp, obs):
    actions, actor_cache = actor.forward(ap, obs)
    q, critic_cache = critic.forward(cp, np.hstack([obs, actions]))
    _, dx = critic.backward(cp, critic_cache, np.full_like(q, -1 / len(obs)))
    n_act = actions.shape[1]
    grads, _ = actor.backward(ap, actor_cache, dx[:, -n_act:] / n_act)
    return -float(q.mean()), grads


def _loss_summed(actor, critic, ap, cp, obs):
    loss, grads = actor_gradient(actor, critic, ap, cp, obs)
    return loss * len(obs), grads


def _loss_of_shape_1(actor, critic, ap, cp, obs):
    actions, actor_cache = actor.forward(ap, obs)
    q, critic_cache = critic.forward(cp, np.hstack([obs, actions]))
    _, dx = critic.backward(cp, critic_cache, np.full_like(q, -1 / len(obs)))
    grads, _ = actor.backward(ap, actor_cache, dx[:, -actions.shape[1]:])
    return -q.mean(axis=0), grads                       # (1,): the critic's output is (B, 1)


def _gradient_sign_only(actor, critic, ap, cp, obs):
    loss, grads = actor_gradient(actor, critic, ap, cp, obs)
    return loss, {k: -g for k, g in grads.items()}


def _differenced_critic(actor, critic, actor_params, critic_params, obs):
    """∂Q/∂a by central differences of critic.forward (critic.backward called, its result
    unused): close to the gradient, not it."""
    actions, actor_cache = actor.forward(actor_params, obs)
    q = critic.forward(critic_params, np.hstack([obs, actions]))[0]
    critic.backward(critic_params, critic.forward(critic_params, np.hstack([obs, actions]))[1],
                    np.ones_like(q))
    dq_da = np.zeros_like(actions)
    for j in range(actions.shape[1]):
        step = np.zeros_like(actions)
        step[:, j] = 1e-6
        up, down = (critic.forward(critic_params, np.hstack([obs, actions + s]))[0][:, 0]
                    for s in (step, -step))
        dq_da[:, j] = (up - down) / 2e-6
    grads, _ = actor.backward(actor_params, actor_cache, -dq_da / len(obs))
    return -float(q.mean()), grads


def _gradient_norm_clipped(actor, critic, actor_params, critic_params, obs):
    loss, grads = actor_gradient(actor, critic, actor_params, critic_params, obs)
    norms = {k: np.linalg.norm(g) for k, g in grads.items()}
    return loss, {k: g * min(1.0, 100.0 / norms[k]) if norms[k] else g for k, g in grads.items()}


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

def _actions_clipped(actor, critic, actor_params, critic_params, obs):
    """The actions clipped to [−1, 1] before the critic, the gradient stopped where clipped."""
    actions, actor_cache = actor.forward(actor_params, obs)
    clipped = np.clip(actions, -1.0, 1.0)
    q, critic_cache = critic.forward(critic_params, np.hstack([obs, clipped]))
    _, dx = critic.backward(critic_params, critic_cache, np.full_like(q, -1.0 / len(obs)))
    da = dx[:, obs.shape[1]:] * (clipped == actions)
    return -float(q.mean()), actor.backward(actor_params, actor_cache, da)[0]


SOLUTION = (actor_gradient,)

RIGHT = {
    "∂Q/∂a with dQ = 1, the actor's gradients scaled by −1/B after": (_unit_dq_then_scaled,),
    "sample by sample, each −Q/B backpropagated alone": (_sample_by_sample,),
}

WRONG = {
    "gradient ascent sign (+mean Q)": (_ascends,),
    "the observation part of ∂Q/∂(o, a)": (_obs_part_of_the_input_gradient,),
    "sum over the batch instead of the mean (1/B forgotten)": (_sum_not_mean,),
    "the mean's 1/B with B hard-coded as 10": (_batch_of_ten,),
    "the gradients clipped to [−1, 1]": (lambda *args: (lambda loss, grads: (loss, {
        k: np.clip(g, -1, 1) for k, g in grads.items()}))(*actor_gradient(*args)),),
    "the loss's sign flipped": (_loss_sign_only,),
    "no backprop: central finite differences of the loss": (_finite_differences,),
    "no backprop: one-sided finite differences of the loss":
        (lambda *a: _finite_differences(*a, central=False, step=1e-7),),
    "∂Q/∂a divided by n_act too": (_mean_over_the_action_too,),
    "the loss summed over the batch": (_loss_summed,),
    "the gradient's sign flipped (the loss right)": (_gradient_sign_only,),
    "the loss as a (1,) array (the mean over axis 0 of Q's (B, 1))": (_loss_of_shape_1,),
    "∂Q/∂a by finite differences of critic.forward (critic.backward's result unused)":
        (_differenced_critic,),
    "each gradient's norm clipped at 100": (_gradient_norm_clipped,),
    "gradients clipped at ±1e250":
        (lambda *args: (lambda loss, grads: (loss, {k: np.clip(g, -1e250, 1e250) for k, g in grads.items()}))(*actor_gradient(*args)),),
    "gradients below 1e-250 flushed to 0":
        (lambda *args: (lambda loss, grads: (loss, {k: np.where(np.abs(g) < 1e-250, 0.0, g) for k, g in grads.items()}))(*actor_gradient(*args)),),
    'the result kept by the identity of its inputs':
        (_kept_by_identity(actor_gradient),),
    'the actions clipped to [−1, 1] before the critic':
        (_actions_clipped,),
    "the batch's mean as 1/(B + 1e-6)":
        (lambda actor, critic, ap, cp, obs: (lambda loss, grads: (loss, {k: g * len(obs) / (len(obs) + 1e-6) for k, g in grads.items()}))(*actor_gradient(actor, critic, ap, cp, obs)),),
}
