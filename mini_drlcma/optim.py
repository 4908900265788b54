"""Adam (Kingma & Ba, 2015) and per-tensor gradient clipping.

Clipping works on the plain parameter dicts of :mod:`mini_drlcma.mlp`; Adam on
those or on one flat parameter vector (:class:`mini_drlcma.mlp.ParamVector`).
(Centered RMSprop, the MinAtar DQN's optimiser, is in :mod:`mini_drlcma.variants.pixels`.)
"""

from __future__ import annotations

import math

import numpy as np

from .mlp import flatten


def check_like(grads: dict, params: dict, name: str = "grads") -> None:
    """Raise ValueError unless ``grads`` has exactly the keys and shapes of ``params``."""
    if grads.keys() != params.keys():
        raise ValueError(f"{name} keys {sorted(grads)} differ from params keys {sorted(params)}")
    for key, p in params.items():
        if np.shape(grads[key]) != p.shape:
            raise ValueError(f"{name}[{key!r}] has shape {np.shape(grads[key])}, "
                             f"params[{key!r}] has {p.shape}")


def clip_by_norm(grads: dict, max_norm: float) -> dict:
    """Scale each tensor whose L2 norm exceeds ``max_norm`` down to that norm.

    Each tensor is clipped separately, not the global norm: the supplement's
    "gradient clipping" as the authors' released code applies it (per parameter
    tensor, ``param_grad_clip=10``: the ``clip_norm`` default of both agents).
    Returns a new dict; tensors under the limit are passed through unchanged.
    """
    if not max_norm > 0:
        raise ValueError(f"max_norm must be positive, got {max_norm}")
    clipped = {}
    for key, g in grads.items():
        norm = np.sqrt(np.vdot(g, g))
        clipped[key] = g * (max_norm / norm) if norm > max_norm else g
    return clipped


def clip_flat_by_norm(flat_grads: np.ndarray, params, max_norm: float) -> np.ndarray:
    """:func:`clip_by_norm` for a gradient laid out like ``params.vector`` (a
    :class:`~mini_drlcma.mlp.ParamVector`): each tensor's part is clipped on its own, in
    a few whole-vector operations instead of a few per tensor."""
    norms = np.sqrt(np.add.reduceat(flat_grads * flat_grads, params.starts))   # per tensor
    scale = np.minimum(1.0, max_norm / np.maximum(norms, 1e-30)).astype(flat_grads.dtype)
    return flat_grads * np.repeat(scale, params.sizes)


class Adam:
    """Adam with bias correction; ``step`` updates the parameters in place.

    m ← β₁ m + (1 − β₁) g,  v ← β₂ v + (1 − β₂) g²,
    p ← p − lr · (m / (1 − β₁ᵗ)) / (sqrt(v / (1 − β₂ᵗ)) + ε)

    Parameters
    ----------
    params : dict of arrays, or one flat vector: the parameters to be optimised (for sizes)
    lr : float, learning rate
    betas : (β₁, β₂), decay rates of the moment estimates, each in [0, 1)
    eps : float, added to the denominator
    """

    def __init__(self, params, lr=1e-3, betas=(0.9, 0.999), eps=1e-8):
        if not lr > 0:
            raise ValueError(f"lr must be positive, got {lr}")
        if not (0 <= betas[0] < 1 and 0 <= betas[1] < 1):
            raise ValueError(f"betas must lie in [0, 1), got {betas}")
        if not eps > 0:
            raise ValueError(f"eps must be positive, got {eps}")
        self.lr, self.betas, self.eps = float(lr), tuple(betas), float(eps)
        flat = params if isinstance(params, np.ndarray) else flatten(params)
        # the moments of all tensors as two flat vectors, in the parameters' dtype
        self.m, self.v = np.zeros_like(flat), np.zeros_like(flat)
        self.t = 0

    def step(self, params, grads) -> None:
        """One Adam update of ``params`` (in place) with ``grads``.

        ``params`` is a dict of arrays (``grads``: same keys and shapes) or one
        flat vector such as :attr:`mlp.ParamVector.vector` (``grads``: a vector
        of the same shape): one NumPy operation for the whole network.
        """
        if isinstance(params, np.ndarray):
            if np.shape(grads) != params.shape:
                raise ValueError(f"grads has shape {np.shape(grads)}, params has {params.shape}")
            params -= self._update(grads)
            return
        check_like(grads, params)
        update = self._update(np.concatenate([np.ravel(grads[k]) for k in params]))
        start = 0
        for p in params.values():
            p -= update[start:start + p.size].reshape(p.shape)
            start += p.size

    def _update(self, g: np.ndarray) -> np.ndarray:
        """Advance the moments with the flat gradient ``g``; return the step to subtract."""
        b1, b2 = self.betas
        self.t += 1
        self.m *= b1
        self.m += (1 - b1) * g                    # m ← β₁ m + (1 − β₁) g
        self.v *= b2
        self.v += (1 - b2) * (g * g)              # v ← β₂ v + (1 − β₂) g²
        # both bias corrections folded into one step size and ε (Python floats,
        # so that a float32 network stays float32):
        # lr m̂ / (sqrt(v̂) + ε) = step · m / (sqrt(v) + ε sqrt(1 − β₂ᵗ))
        step = self.lr * math.sqrt(1 - b2 ** self.t) / (1 - b1 ** self.t)
        update = self.m / (np.sqrt(self.v) + self.eps * math.sqrt(1 - b2 ** self.t))
        update *= step
        return update
