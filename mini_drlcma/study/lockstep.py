"""A CMA-ES generation played in lockstep: every candidate's episode one step at a time.

:meth:`Trial.score <mini_drlcma.finetune.Trial.score>` plays the λ candidates
(× K rollouts) of a generation one after another, one forward pass per env
step for one observation. Here all λ·K episodes advance together: at each step
one pass of the frozen encoder over the observations of every episode still
running, then one pass of the λ·K heads, stacked along a first axis
(candidate k's head parameters at index k), then each env steps. The same
numbers are computed per episode; only the grouping of the arithmetic
changes (float32 rounding may differ in the last bit, which the test bounds).

:func:`lockstep_episodes` is used by :func:`mini_drlcma.study.runtime.run_trial`, in
the trial's process or, split in chunks of candidates, in worker processes.
"""

from __future__ import annotations

import numpy as np

from ..mlp import MLP, activate, layer_norm
from ..policy import action_scale, scale_action


def stacked_forward(net: MLP, stacked: dict, x: np.ndarray) -> np.ndarray:
    """N copies of ``net`` at once: row i of ``x`` (N, n_in) through the parameters
    ``stacked[name][i]`` (each array of ``stacked`` has a first axis of N). Returns (N, n_out)."""
    for layer in net.layers:
        z = np.matmul(x[:, None, :], stacked[layer.W])[:, 0] + stacked[layer.b]  # (N,1,n)@(N,n,m)
        if layer.normed:
            z = layer_norm(z, stacked[layer.gain], stacked[layer.shift])[0]
        x = activate(layer.activation, z)
    return x


def stack_heads(policy, X: np.ndarray) -> dict:
    """The head parameters of the candidates X (N, n), flattened as ``policy.head_vector``,
    as a dict of arrays with a first axis of N, in the policy's dtype."""
    X = np.asarray(X, dtype=policy.dtype)
    stacked, start = {}, 0
    for key, value in policy.head_params.items():
        stacked[key] = X[:, start:start + value.size].reshape(len(X), *value.shape)
        start += value.size
    return stacked


def env_actions(policy, outputs: np.ndarray) -> list:
    """``policy.to_env`` of each row of head outputs (N, n_out), in one array operation
    for all rows: a list of N env actions."""
    if policy.discrete:
        return outputs.argmax(axis=1).tolist()
    return list(scale_action(outputs, *action_scale(policy.action_low, policy.action_high)))


def lockstep_episodes(envs: list, policy, X: np.ndarray, seeds: np.ndarray) -> tuple:
    """(returns, frames), both (λ, K): the undiscounted return and the length of each
    candidate head of X (λ, n) of ``policy`` on each of its K env seeds (λ, K), all
    episodes stepped together on ``envs`` (at least λ·K of them)."""
    n_candidates, k = seeds.shape
    heads = stack_heads(policy, np.repeat(X, k, axis=0))           # episode e: candidate e // K
    seeds = seeds.ravel()
    obs = [env.reset(seed=int(s))[0] for env, s in zip(envs, seeds)]
    totals, frames = [0.0] * len(seeds), [0] * len(seeds)
    running = np.arange(len(seeds))
    while running.size:
        features = policy.features(np.asarray([obs[e] for e in running], dtype=policy.dtype))
        outputs = stacked_forward(policy.head, {name: p[running] for name, p in heads.items()},
                                  features)                         # (running, n_out)
        still = []
        for e, action in zip(running.tolist(), env_actions(policy, outputs)):
            obs[e], reward, terminated, truncated, _ = envs[e].step(action)
            totals[e] += float(reward)
            frames[e] += 1
            if not (terminated or truncated):
                still.append(e)
        running = np.array(still, dtype=np.int64)
    return (np.array(totals).reshape(n_candidates, k),
            np.array(frames, dtype=np.int64).reshape(n_candidates, k))
