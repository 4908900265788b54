"""Losses with their gradients, for the networks of :mod:`mini_drlcma.mlp`.

The losses of a prediction (Huber, squared error, softmax cross-entropy)
return ``(loss, dpred)``: the mean over the elements (or rows) and its
gradient, which carries that 1/size and is what ``MLP.backward`` takes.
:func:`l2_penalty` is a loss of the parameters and returns their gradients.
DDPG uses Huber on the TD error; DQN Huber, the policy head's cross-entropy
and L2; the tutorials the squared error.
"""

from __future__ import annotations

import numpy as np


def _check_pair(pred, target):
    if np.shape(pred) != np.shape(target):
        raise ValueError(f"pred and target must have the same shape, "
                         f"got {np.shape(pred)} and {np.shape(target)}")


def huber(pred: np.ndarray, target: np.ndarray, delta: float = 1.0):
    """Huber loss, mean over elements: ½e² if |e| ≤ δ else δ(|e| − ½δ).

    Returns ``(loss, dpred)``; ``pred`` and ``target`` have the same shape.
    """
    _check_pair(pred, target)
    err = pred - target
    abs_err = np.abs(err)
    quad = np.minimum(abs_err, delta)
    loss = np.mean(0.5 * quad * quad + delta * (abs_err - quad))
    return loss, np.clip(err, -delta, delta) / err.size


def squared_error(pred: np.ndarray, target: np.ndarray):
    """Mean of ½(pred − target)². Returns ``(loss, dpred)``."""
    _check_pair(pred, target)
    err = pred - target
    return 0.5 * np.mean(err * err), err / err.size


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax of a (B, K) array, computed stably."""
    e = np.exp(logits - logits.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


def softmax_cross_entropy(logits: np.ndarray, labels: np.ndarray):
    """Mean negative log-likelihood of integer ``labels`` (B,) under softmax(logits (B, K)).

    Returns ``(loss, dlogits)`` with ``dlogits = (softmax − onehot) / B``.
    """
    if logits.ndim != 2 or np.shape(labels) != (logits.shape[0],):
        raise ValueError(f"logits must be (B, K) and labels (B,), "
                         f"got {logits.shape} and {np.shape(labels)}")
    batch = logits.shape[0]
    rows = np.arange(batch)
    shifted = logits - logits.max(axis=1, keepdims=True)
    log_z = np.log(np.exp(shifted).sum(axis=1))
    loss = np.mean(log_z - shifted[rows, labels])
    dlogits = softmax(logits)
    dlogits[rows, labels] -= 1.0
    return loss, dlogits / batch


def l2_penalty(params: dict, coef: float, keys=None):
    """``coef · Σ ‖p‖²`` over ``keys`` (default: the weight matrices ``W*``).

    Returns ``(loss, grads)``; ``grads`` holds ``2·coef·p`` for those keys only.
    """
    keys = [k for k in params if k.startswith("W")] if keys is None else list(keys)
    loss = coef * sum(float(np.sum(params[k] ** 2)) for k in keys)
    return loss, {k: 2.0 * coef * params[k] for k in keys}
