"""The paper's split policy π(o) = h(g(o; θ_s); θ_a) ([dB20] sec. 4.1).

``g`` is the state encoder (parameters θ_s; ``None`` means the identity, as
for DDPG on Magman where the whole actor is the head) and ``h`` the
action-selection head (parameters θ_a). CMA-ES only ever sees the flat
vector of θ_a: :meth:`Policy.head_vector` and :meth:`Policy.with_head`.
(A policy's file is written and read by :mod:`mini_drlcma.study.results`.)
"""

from __future__ import annotations

import numpy as np

from .mlp import MLP, flatten, unflatten


class Policy:
    """A greedy policy made of an encoder g and a head h.

    Parameters
    ----------
    encoder : MLP, ConvNet or None
        g; None is the identity (s̄ = o).
    encoder_params : dict (empty when ``encoder`` is None)
    head : MLP
        h, from s̄ to (B, n_out): actions in [−1, 1] (continuous) or logits (discrete).
    head_params : dict
    action_low, action_high : (n_out,) arrays or None
        Bounds of a continuous action space: the head's output in [−1, 1] is
        rescaled to them. None for a discrete policy (``act`` returns argmax).

    The policy computes in the dtype of its head parameters (:attr:`dtype`):
    observations are cast to it, and a head vector from CMA-ES (float64) is
    cast to it by :meth:`with_head`.
    """

    def __init__(self, encoder, encoder_params, head, head_params,
                 action_low=None, action_high=None):
        self.encoder, self.encoder_params = encoder, encoder_params
        self.head, self.head_params = head, head_params
        self.discrete = action_low is None
        self.action_low = None if self.discrete else np.asarray(action_low, np.float64)
        self.action_high = None if self.discrete else np.asarray(action_high, np.float64)
        self.dtype = next(iter(head_params.values())).dtype
        if not self.discrete:
            self._mid, self._half_range = action_scale(self.action_low, self.action_high)

    # --- evaluation ---------------------------------------------------------

    def features(self, obs: np.ndarray) -> np.ndarray:
        """s̄ = g(o; θ_s) for a batch of observations (B, obs_dim) or images
        (B, H, W, C) → (B, d)."""
        if self.encoder is None:
            return obs
        return self.encoder.forward(self.encoder_params, obs)[0]

    def head_output(self, features: np.ndarray, head_params=None) -> np.ndarray:
        """h(s̄; θ_a) for (B, d) features → (B, n_out); ``head_params`` default θ_a."""
        params = self.head_params if head_params is None else head_params
        return self.head.forward(params, features)[0]

    def to_env(self, out: np.ndarray):
        """One head output (n_out,) → an env action (rescaled, or the argmax index)."""
        if self.discrete:
            return int(np.argmax(out))
        return scale_action(out, self._mid, self._half_range)

    def act(self, obs):
        """The greedy action for one observation (obs_dim,) or image (H, W, C), no
        exploration noise."""
        x = np.asarray(obs, dtype=self.dtype)
        expected = (self.head if self.encoder is None else self.encoder).in_shape
        if x.shape != expected:
            raise ValueError(f"obs must be one observation of shape {expected}, "
                             f"got shape {x.shape}")
        if self.encoder is not None:
            x = self.encoder.predict(self.encoder_params, x)
        return self.to_env(self.head.predict(self.head_params, x))

    # --- the head as a flat vector (for CMA-ES) ------------------------------

    def head_vector(self) -> np.ndarray:
        """θ_a as one 1-D vector (a copy)."""
        return flatten(self.head_params)

    def with_head(self, vec: np.ndarray) -> "Policy":
        """A new policy with head θ_a = ``vec`` (cast to :attr:`dtype`); the encoder θ_s
        is shared, untouched."""
        head = unflatten(np.asarray(vec, dtype=self.dtype), like=self.head_params)
        return Policy(self.encoder, self.encoder_params, self.head, head,
                      self.action_low, self.action_high)


def split_head(policy: Policy, head_layers: int) -> Policy:
    """The same function π with only its last ``head_layers`` layers as the head θ_a
    (the split π(o) = h(g(o; θ_s); θ_a) of [dB20] sec. 4.1, moved).

    For a policy without an encoder (DDPG's actor, where the whole network is
    the head): its first layers become a frozen encoder g (θ_s), the rest the
    head h that CMA-ES tunes. ``policy.act`` and the new policy's agree exactly.
    """
    net, params = policy.head, policy.head_params
    if policy.encoder is not None:
        raise ValueError("split_head needs a policy without an encoder (the whole network as head)")
    if not 1 <= head_layers <= net.n_layers:
        raise ValueError(f"head_layers must lie in 1..{net.n_layers}, got {head_layers}")
    if head_layers == net.n_layers:
        return policy
    cut = net.n_layers - head_layers  # layers 0..cut-1 form the encoder
    encoder = MLP(net.sizes[:cut + 1], net.activation, net.layer_norm,
                  out_activation=net.activation, out_layer_norm=net.layer_norm)
    head = MLP(net.sizes[cut:], net.activation, net.layer_norm, net.out_activation, net.out_init)
    enc_params, head_params = {}, {}
    for key, value in params.items():
        name = key.rstrip("0123456789")  # "W", "b", "gain" or "shift"
        layer = int(key[len(name):])
        if layer < cut:
            enc_params[key] = value.copy()
        else:
            head_params[f"{name}{layer - cut}"] = value.copy()
    return Policy(encoder, enc_params, head, head_params, policy.action_low, policy.action_high)


def action_scale(low: np.ndarray, high: np.ndarray) -> tuple:
    """``(mid, half_range)`` of an action Box [low, high], for :func:`scale_action`."""
    return (high + low) / 2, (high - low) / 2


def scale_action(out: np.ndarray, mid: np.ndarray, half_range: np.ndarray) -> np.ndarray:
    """A head output in [−1, 1] (n_out,) → the env action mid + half_range · out in [low, high]."""
    return mid + half_range * out
