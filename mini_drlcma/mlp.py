"""A multi-layer perceptron with hand-written backpropagation.

Parameters live in a plain ``dict`` of float64 arrays, never inside the
network object; ``forward`` returns a cache and ``backward`` takes it, so
nothing is hidden between calls. Each building block (dense layer, layer
norm, activation, loss) has its forward and backward rules side by side.

Layer order for every hidden layer ``i``::

    z = x @ W{i} + b{i}          dense
    ẑ = (z − mean z) / std z     layer norm (Ba et al., 2016) ...
    h = ẑ · gain{i} + shift{i}   ... with learned gain and shift
    x = act(h)                   tanh | relu | identity

and for the output layer: ``y = out_act(x @ W{L} + b{L})`` (with layer norm
before ``out_act`` only when ``out_layer_norm`` is set).

Shapes: B is the batch size; every array argument is 2-D ``(B, width)``.
"""

from __future__ import annotations

import numpy as np

LN_EPS = 1e-5  # added to the variance inside layer norm


# --- activations: forward and backward side by side -------------------------

def activate(name: str, h: np.ndarray) -> np.ndarray:
    """Apply activation ``name`` elementwise to ``h``."""
    if name == "tanh":
        return np.tanh(h)
    if name == "relu":
        return np.maximum(h, 0.0)
    return h  # identity


def activate_backward(name: str, a: np.ndarray, da: np.ndarray) -> np.ndarray:
    """Gradient w.r.t. the activation's input, given its output ``a``."""
    if name == "tanh":
        return da * (1.0 - a * a)  # d tanh(h)/dh = 1 − tanh²
    if name == "relu":
        return da * (a > 0.0)
    return da


ACTIVATIONS = ("tanh", "relu", "identity")


def _check_activation(name: str, arg: str) -> None:
    if name not in ACTIVATIONS:
        raise ValueError(f"{arg} must be one of {ACTIVATIONS}, got {name!r}")


# --- layer norm: forward and backward side by side --------------------------

def layer_norm(z: np.ndarray, gain: np.ndarray, shift: np.ndarray):
    """Normalise each row of ``z`` (B, n) to zero mean and unit variance.

    Returns ``(h, z_hat, inv_std)`` with ``h = z_hat · gain + shift``.
    Row means are taken as ``z @ (1/n)`` (a matrix-vector product is faster
    than ``mean(axis=1)`` at these sizes).
    """
    row_mean = np.full(z.shape[1], 1.0 / z.shape[1])
    z_hat = z - (z @ row_mean)[:, None]                            # centred rows (B, n)
    inv_std = 1.0 / np.sqrt((z_hat * z_hat) @ row_mean + LN_EPS)[:, None]  # (B, 1)
    z_hat *= inv_std                                               # in place: fewer temporaries
    h = z_hat * gain
    h += shift
    return h, z_hat, inv_std


def layer_norm_backward(dh, z_hat, inv_std, gain):
    """Backward of :func:`layer_norm`: returns ``(dz, dgain, dshift)``."""
    col_sum = np.ones(dh.shape[0])
    dgain = col_sum @ (dh * z_hat)                                 # Σ over the batch
    dshift = col_sum @ dh
    dz_hat = dh * gain                                             # (B, n)
    row_mean = np.full(z_hat.shape[1], 1.0 / z_hat.shape[1])
    # dz = (1/σ) (dẑ − mean(dẑ) − ẑ · mean(dẑ · ẑ)), means over the row
    dz = dz_hat - (dz_hat @ row_mean)[:, None]
    dz -= z_hat * ((dz_hat * z_hat) @ row_mean)[:, None]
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
        cache : list, one tuple per layer, for :meth:`backward`
        """
        self._check_input(x, "x", self.sizes[0])
        cache = []
        for i in range(self.n_layers):
            last = i == self.n_layers - 1
            z = x @ params[f"W{i}"]  # (B, n_i) @ (n_i, n_i+1)
            z += params[f"b{i}"]
            z_hat = inv_std = None
            if self.normed(i):
                z, z_hat, inv_std = layer_norm(z, params[f"gain{i}"], params[f"shift{i}"])
            a = activate(self.out_activation if last else self.activation, z)
            cache.append((x, z_hat, inv_std, a))
            x = a
        return x, cache

    def predict_one(self, params: dict, x: np.ndarray) -> np.ndarray:
        """The forward pass for one observation (n_in,) → (n_out,), without a cache.

        The same maths as :meth:`forward`, written for 1-D vectors: acting
        happens once per env step, so this path is kept short.
        """
        for i in range(self.n_layers):
            last = i == self.n_layers - 1
            z = x @ params[f"W{i}"] + params[f"b{i}"]
            if self.normed(i):
                c = z - z.sum() / z.size                 # (sum/n is faster than mean here)
                z = c * (params[f"gain{i}"] / np.sqrt(c @ c / c.size + LN_EPS)) + params[f"shift{i}"]
            x = activate(self.out_activation if last else self.activation, z)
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
        batch = cache[-1][3].shape[0]
        if not isinstance(dy, np.ndarray) or dy.shape != (batch, self.sizes[-1]):
            raise ValueError(f"dy must have shape {(batch, self.sizes[-1])}, "
                             f"got {getattr(dy, 'shape', type(dy).__name__)}")
        grads = {}
        da = dy
        for i in reversed(range(self.n_layers)):
            last = i == self.n_layers - 1
            x, z_hat, inv_std, a = cache[i]
            dz = activate_backward(self.out_activation if last else self.activation, a, da)
            if z_hat is not None:
                dz, dgain, dshift = layer_norm_backward(dz, z_hat, inv_std, params[f"gain{i}"])
                if param_grads:
                    grads[f"gain{i}"], grads[f"shift{i}"] = dgain, dshift
            if param_grads:
                grads[f"W{i}"] = x.T @ dz  # (n_i, B) @ (B, n_i+1)
                grads[f"b{i}"] = np.ones(len(dz)) @ dz  # Σ over the batch
            da = dz @ params[f"W{i}"].T  # (B, n_i+1) @ (n_i+1, n_i)
        return ({k: grads[k] for k in params} if param_grads else {}), da


# --- flat vectors (what CMA-ES and parameter noise work on) -----------------

def flatten(params: dict) -> np.ndarray:
    """Concatenate all arrays of ``params`` (in key order) into one 1-D vector."""
    return np.concatenate([np.ravel(v) for v in params.values()])


def unflatten(vec: np.ndarray, like: dict, copy: bool = True) -> dict:
    """Inverse of :func:`flatten`: a new dict shaped like ``like`` from ``vec``.

    ``copy=False`` returns views into ``vec`` instead (``vec`` must then be a
    float64 array): writing to the dict's arrays writes to ``vec`` and back.
    """
    if not copy and not (isinstance(vec, np.ndarray) and vec.dtype == np.float64):
        raise TypeError(f"vec must be a float64 array when copy=False, got {type(vec).__name__}")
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


# --- losses: value and gradient w.r.t. the prediction, mean over the batch ---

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
