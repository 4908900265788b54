"""A multi-layer perceptron with hand-written backpropagation.

Parameters live in a plain ``dict`` of arrays, never inside the network
object; ``forward`` returns a cache and ``backward`` takes it, so nothing is
hidden between calls. Each building block (dense layer, layer norm,
activation) has its forward and backward rules side by side; the losses,
with their gradients, are in :mod:`mini_drlcma.losses`. The
maths runs in the dtype of the parameters: float64 for gradient checks and
the exercises, float32 for training (the agents' ``dtype`` field).

Layer order for every hidden layer ``i``::

    z = x @ W{i} + b{i}          dense
    ẑ = (z − mean z) / std z     layer norm (Ba et al., 2016) ...
    h = ẑ · gain{i} + shift{i}   ... with learned gain and shift
    x = act(h)                   tanh | relu | identity

and for the output layer: ``y = out_act(x @ W{L} + b{L})`` (with layer norm
before ``out_act`` only when ``out_layer_norm`` is set).

Shapes: B is the batch size; every array argument is 2-D ``(B, width)``.
Read :meth:`MLP.forward` and :meth:`MLP.backward` first, with
:func:`layer_norm` / :func:`layer_norm_backward` beside them.

Speed: the networks here are small (64 units), so the time goes into the
number of NumPy calls, not the arithmetic. Two things keep that number low:
the training code keeps each network's parameters in one flat vector
(:class:`ParamVector`), so that an optimiser step is a few operations for the
whole network; and batch sums are ``.sum(axis=0)`` on contiguous arrays.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

LN_EPS = 1e-5  # added to the variance inside layer norm


# --- activations: forward and backward side by side -------------------------

def activate(name: str, h: np.ndarray) -> np.ndarray:
    """Apply activation ``name`` elementwise to ``h``."""
    if name == "tanh":
        return np.tanh(h)
    if name == "relu":
        return np.maximum(h, 0)
    return h  # identity


def activate_backward(name: str, a: np.ndarray, da: np.ndarray) -> np.ndarray:
    """Gradient w.r.t. the activation's input, given its output ``a``."""
    if name == "tanh":
        return da * (1 - a * a)  # d tanh(h)/dh = 1 − tanh²
    if name == "relu":
        return da * (a > 0)
    return da


ACTIVATIONS = ("tanh", "relu", "identity")


def _check_activation(name: str, arg: str) -> None:
    if name not in ACTIVATIONS:
        raise ValueError(f"{arg} must be one of {ACTIVATIONS}, got {name!r}")


# --- layer norm: forward and backward side by side --------------------------

def layer_norm(z: np.ndarray, gain: np.ndarray, shift: np.ndarray):
    """Normalise each row of ``z`` (B, n), or one vector (n,), to zero mean and unit variance.

    Returns ``(h, z_hat, inv_std)``: ``h = z_hat · gain + shift``, the
    normalised rows ``z_hat`` (same shape as ``z``) and ``inv_std = 1 / std``
    per row (B, 1). Means are sums over the last axis divided by n (a row's
    numbers do not depend on the other rows: a matrix product with a vector
    of 1/n would be faster, but BLAS rounds the last rows of a batch
    differently, so a row's layer norm would depend on the batch size).
    """
    n = z.shape[-1]
    z_hat = z - z.sum(axis=-1, keepdims=True) / n                                # centred
    inv_std = ((z_hat * z_hat).sum(axis=-1, keepdims=True) / n + LN_EPS) ** -0.5
    z_hat *= inv_std                                                            # normalised
    h = z_hat * gain
    h += shift
    return h, z_hat, inv_std


def layer_norm_backward(dh, z_hat, inv_std, gain):
    """Backward of :func:`layer_norm` for (B, n) arrays: returns ``(dz, dgain, dshift)``.

    With ``g = ∂loss/∂ẑ = dh · gain``, means taken over each row:
    ``dz = (g − mean g − ẑ · mean(g · ẑ)) / std``.
    """
    dgain = (dh * z_hat).sum(axis=0)   # Σ over the batch
    dshift = dh.sum(axis=0)
    dz_hat = dh * gain                 # (B, n)
    n = z_hat.shape[1]
    dz = dz_hat - dz_hat.sum(axis=1, keepdims=True) / n
    dz -= z_hat * ((dz_hat * z_hat).sum(axis=1, keepdims=True) / n)
    dz *= inv_std
    return dz, dgain, dshift


# --- the network -------------------------------------------------------------

class MLP:
    """Architecture of a fully connected network (it holds no parameters).

    Parameters
    ----------
    sizes : sequence of int
        Layer widths ``[n_in, hidden..., n_out]``, at least two entries.
    activation : str
        Hidden activation: ``"tanh"``, ``"relu"`` or ``"identity"``.
    layer_norm : bool
        Layer norm between each hidden dense layer and its activation.
    out_activation : str
        Output activation, one of the same three names.
    out_layer_norm : bool
        Layer norm on the output layer too (before ``out_activation``): for
        an encoder cut from a deeper network (see ``policy.split_head``).
    out_init : float or None
        If given, the output layer's weights and biases are drawn from
        uniform(±out_init) (DDPG [L16] uses 3e-3); otherwise like a hidden
        layer: weights uniform(±sqrt(1/fan_in)), biases 0.
    """

    def __init__(self, sizes, activation="tanh", layer_norm=True,
                 out_activation="identity", out_init=None, out_layer_norm=False):
        sizes = [int(s) for s in sizes]
        if len(sizes) < 2:
            raise ValueError(f"sizes needs at least 2 entries (in, out), got {sizes}")
        if min(sizes) < 1:
            raise ValueError(f"sizes must all be positive widths, got {sizes}")
        _check_activation(activation, "activation")
        _check_activation(out_activation, "out_activation")
        if out_init is not None and not out_init > 0:
            raise ValueError(f"out_init must be positive or None, got {out_init}")
        self.sizes = sizes
        self.activation = activation
        self.layer_norm = bool(layer_norm)
        self.out_activation = out_activation
        self.out_init = out_init
        self.out_layer_norm = bool(out_layer_norm)
        self.n_layers = len(sizes) - 1
        self.layers = [Layer(f"W{i}", f"b{i}", f"gain{i}", f"shift{i}", self.normed(i),
                             self.out_activation if i == self.n_layers - 1 else self.activation)
                       for i in range(self.n_layers)]

    @property
    def out_size(self) -> int:
        """Width of the output."""
        return self.sizes[-1]

    @property
    def in_shape(self) -> tuple:
        """The shape of one input."""
        return (self.sizes[0],)

    def normed(self, i: int) -> bool:
        """Whether layer ``i`` has layer norm."""
        return self.layer_norm and (i < self.n_layers - 1 or self.out_layer_norm)

    def init(self, rng: np.random.Generator) -> dict:
        """Fresh parameters drawn from ``rng``: a dict of float64 arrays."""
        params = {}
        for i, (fan_in, fan_out) in enumerate(zip(self.sizes[:-1], self.sizes[1:])):
            last = i == self.n_layers - 1
            if last and self.out_init is not None:
                params[f"W{i}"] = rng.uniform(-self.out_init, self.out_init, (fan_in, fan_out))
                params[f"b{i}"] = rng.uniform(-self.out_init, self.out_init, fan_out)
            else:
                bound = np.sqrt(1.0 / fan_in)
                params[f"W{i}"] = rng.uniform(-bound, bound, (fan_in, fan_out))
                params[f"b{i}"] = np.zeros(fan_out)
            if self.normed(i):
                params[f"gain{i}"] = np.ones(fan_out)
                params[f"shift{i}"] = np.zeros(fan_out)
        return params

    def _check_input(self, x, name, width):
        if not isinstance(x, np.ndarray) or x.ndim != 2 or x.shape[1] != width:
            shape = getattr(x, "shape", type(x).__name__)
            raise ValueError(f"{name} must be a 2-D array (B, {width}), got shape {shape}")

    def forward(self, params: dict, x: np.ndarray):
        """Forward pass.

        Parameters
        ----------
        params : dict of arrays, from :meth:`init`
        x : (B, n_in) array

        Returns
        -------
        y : (B, n_out) array
        cache : list of :class:`LayerCache`, one per layer, for :meth:`backward`
        """
        self._check_input(x, "x", self.sizes[0])
        cache = []
        for layer in self.layers:
            z = x @ params[layer.W] + params[layer.b]   # (B, n_i) @ (n_i, n_i+1)
            h, z_hat, inv_std = z, None, None
            if layer.normed:
                h, z_hat, inv_std = layer_norm(z, params[layer.gain], params[layer.shift])
            out = activate(layer.activation, h)
            cache.append(LayerCache(x, z_hat, inv_std, out))
            x = out
        return x, cache

    def predict(self, params: dict, x: np.ndarray) -> np.ndarray:
        """The output of :meth:`forward` without a cache, for (B, n_in) or one (n_in,)
        observation (the acting path, once per env step: kept short)."""
        for layer in self.layers:
            z = x @ params[layer.W] + params[layer.b]
            h = layer_norm(z, params[layer.gain], params[layer.shift])[0] if layer.normed else z
            x = activate(layer.activation, h)
        return x

    def backward(self, params: dict, cache: list, dy: np.ndarray, param_grads: bool = True):
        """Backward pass: gradients of a scalar loss given ``dy = ∂loss/∂y``.

        Parameters
        ----------
        params : dict, the parameters used in the forward pass
        cache : list, from :meth:`forward`
        dy : (B, n_out) array
        param_grads : bool
            False skips the parameter gradients (``grads`` is then empty):
            for when only ``dx`` is needed, as in DDPG's actor step.

        Returns
        -------
        grads : dict with the same keys and shapes as ``params`` (or empty)
        dx : (B, n_in) array, ∂loss/∂x
        """
        expected = (cache[-1].out.shape[0], self.sizes[-1])
        if not isinstance(dy, np.ndarray) or dy.shape != expected:
            raise ValueError(f"dy must have shape {expected}, "
                             f"got {getattr(dy, 'shape', type(dy).__name__)}")
        grads = {}
        d_out = dy
        for layer, saved in zip(reversed(self.layers), reversed(cache)):
            dz = activate_backward(layer.activation, saved.out, d_out)   # ∂loss/∂h
            if layer.normed:
                dz, dgain, dshift = layer_norm_backward(dz, saved.z_hat, saved.inv_std,
                                                        params[layer.gain])
                if param_grads:
                    grads[layer.gain], grads[layer.shift] = dgain, dshift
            if param_grads:
                grads[layer.W] = saved.x.T @ dz   # (n_i, B) @ (B, n_i+1)
                grads[layer.b] = dz.sum(axis=0)   # Σ over the batch
            d_out = dz @ params[layer.W].T        # (B, n_i+1) @ (n_i+1, n_i): ∂loss/∂x
        return ({k: grads[k] for k in params} if param_grads else {}), d_out


class Layer(NamedTuple):
    """Layer i of an MLP: the names of its parameters and what it computes."""
    W: str           # "W{i}", weights (n_i, n_i+1)
    b: str           # "b{i}", biases (n_i+1,)
    gain: str        # "gain{i}", layer-norm gain (only if normed)
    shift: str       # "shift{i}", layer-norm shift (only if normed)
    normed: bool     # layer norm before the activation
    activation: str  # "tanh", "relu" or "identity"


class LayerCache(NamedTuple):
    """What :meth:`MLP.backward` needs of one layer's forward pass."""
    x: np.ndarray             # the layer's input (B, n_i)
    z_hat: np.ndarray | None  # layer norm's normalised rows (B, n_i+1), None without it
    inv_std: np.ndarray | None  # layer norm's 1 / std per row (B, 1)
    out: np.ndarray           # the activation's output (B, n_i+1)


# --- flat vectors (what CMA-ES and parameter noise work on) -----------------

def flatten(params: dict) -> np.ndarray:
    """Concatenate all arrays of ``params`` (in key order) into one 1-D vector."""
    return np.concatenate([np.ravel(v) for v in params.values()])


def unflatten(vec: np.ndarray, like: dict, copy: bool = True) -> dict:
    """Inverse of :func:`flatten`: a new dict shaped like ``like`` from ``vec``.

    The arrays take ``vec``'s dtype if it is a float array, else float64.
    ``copy=False`` returns views into ``vec`` instead (``vec`` must then be a
    float NumPy array): writing to the dict's arrays writes to ``vec``.
    """
    if not copy and not (isinstance(vec, np.ndarray) and vec.dtype.kind == "f"):
        raise TypeError(f"vec must be a float NumPy array when copy=False, "
                        f"got {type(vec).__name__}")
    if not (isinstance(vec, np.ndarray) and vec.dtype.kind == "f"):
        vec = np.asarray(vec, dtype=np.float64)
    total = sum(v.size for v in like.values())
    if vec.ndim != 1 or vec.size != total:
        raise ValueError(f"vec must be 1-D with {total} entries, got shape {vec.shape}")
    out, start = {}, 0
    for key, v in like.items():
        view = vec[start:start + v.size].reshape(v.shape)
        out[key] = view.copy() if copy else view
        start += v.size
    return out


class ParamVector:
    """A network's parameters kept in one flat vector and read through named views.

    ``vector`` is one 1-D array holding every parameter of the network;
    ``views`` is the usual parameter dict (``W0``, ``b0``, ``gain0``, …) whose
    arrays are reshaped windows into ``vector``, so writing to either changes
    both. The MLP reads ``views``; whole-network operations — an Adam step,
    the soft target update θ⁻ ← τ θ + (1 − τ) θ⁻, a hard target copy — are then
    one NumPy operation on ``vector`` instead of one per tensor. With small
    networks the number of NumPy calls, not the arithmetic, is what costs time.

    Parameters
    ----------
    params : dict of arrays, e.g. from :meth:`MLP.init` (copied, not kept)
    dtype : the dtype of the vector (float32 for training, float64 for checks)
    """

    def __init__(self, params: dict, dtype=np.float64):
        self.vector = flatten(params).astype(dtype)
        self.views = unflatten(self.vector, like=params, copy=False)
        self.sizes = np.array([v.size for v in self.views.values()])   # per tensor, in order
        self.starts = np.cumsum(self.sizes) - self.sizes
        # 1 on the entries of the weight matrices W*, 0 elsewhere (for an L2 penalty)
        self.weight_mask = np.concatenate([np.full(v.size, k.startswith("W"), dtype)
                                           for k, v in self.views.items()])

    def copy(self) -> "ParamVector":
        """An independent copy (for a target network)."""
        return ParamVector(self.views, self.vector.dtype)

    def flat(self, grads: dict) -> np.ndarray:
        """``grads`` (keyed like ``views``) as one vector in the order of ``vector``."""
        return np.concatenate([grads[k].ravel() for k in self.views])
