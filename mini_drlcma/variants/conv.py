"""A convolutional encoder for image observations, with hand-written backpropagation.

The network of the MinAtar DQN (Young & Tian, 2019), a small cousin of the
Atari network of [M15] that [dB20] sec. 5 uses on pixels::

    u = relu(conv_k×k(o; conv_W, conv_b))     one convolution, stride 1, valid padding
    s̄ = dense layers (ReLU) of flatten(u)      an :class:`~mini_drlcma.mlp.MLP`, or
                                               flatten(u) itself without dense layers

As in the paper's Atari networks (sec. 5, after [P18]), DQN's MinAtar preset
puts the policy head right after the convolution (``dense=()``) and gives the
Q head the dense layer.

Observations are (B, H, W, C) arrays, channels last as gymnasium's Box
images are (bool or float; they are cast to the parameters' dtype).

The convolution is a matrix product (im2col): every k×k patch of the input
becomes one row of ``cols`` (B·H'·W', k·k·C), the kernel ``conv_W`` (k, k, C, F)
one (k·k·C, F) matrix, and ``u = cols @ W + b`` holds every output pixel of
every filter at once. Backward is the same product transposed:
``∂W = colsᵀ @ ∂u``, and ``∂cols = ∂u @ Wᵀ`` is summed back onto the pixels
each patch came from (:func:`col2im`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ..mlp import MLP


def im2col(x: np.ndarray, k: int) -> np.ndarray:
    """The k×k patches of images ``x`` (B, H, W, C): (B, H−k+1, W−k+1, k·k·C).

    Entry ``[b, i, j]`` is the patch ``x[b, i:i+k, j:j+k, :]`` flattened in
    (row, column, channel) order, the order of ``conv_W.reshape(k·k·C, F)``.
    """
    batch, height, width, channels = x.shape
    # every k×k window as a view (B, H', W', C, k, k), reordered to (row, column,
    # channel) and copied once into rows
    windows = sliding_window_view(x, (k, k), axis=(1, 2)).transpose(0, 1, 2, 4, 5, 3)
    return windows.reshape(batch, height - k + 1, width - k + 1, k * k * channels)


def col2im(dcols: np.ndarray, k: int, in_shape: tuple) -> np.ndarray:
    """Adjoint of :func:`im2col`: patch gradients (B, H', W', k·k·C) summed onto the
    pixels they came from, (B, H, W, C)."""
    batch, out_h, out_w, _ = dcols.shape
    height, width, channels = in_shape
    dx = np.zeros((batch, height, width, channels), dcols.dtype)
    for n, (di, dj) in enumerate((di, dj) for di in range(k) for dj in range(k)):
        dx[:, di:di + out_h, dj:dj + out_w, :] += dcols[..., n * channels:(n + 1) * channels]
    return dx


class ConvCache(NamedTuple):
    """What :meth:`ConvNet.backward` needs of a forward pass."""
    cols: np.ndarray   # the input's patches, (B·H'·W', k·k·C)
    u: np.ndarray      # relu(conv), (B·H'·W', F)
    dense: list        # the dense MLP's cache


class ConvNet:
    """Architecture of the conv encoder (it holds no parameters, like :class:`MLP`).

    Parameters
    ----------
    in_shape : (H, W, C), one observation
    channels : F, the number of k×k filters
    kernel : k
    dense : widths of the dense ReLU layers after the convolution (may be empty);
        the last one is the size of s̄
    """

    def __init__(self, in_shape, channels=16, kernel=3, dense=(128,)):
        self.in_shape = tuple(int(s) for s in in_shape)
        if len(self.in_shape) != 3 or min(self.in_shape) < 1:
            raise ValueError(f"in_shape must be (H, W, C) positive, got {in_shape}")
        if not 1 <= kernel <= min(self.in_shape[:2]):
            raise ValueError(f"kernel must lie in 1..{min(self.in_shape[:2])}, got {kernel}")
        if channels < 1 or any(int(w) < 1 for w in dense):
            raise ValueError(f"channels and dense widths must be >= 1, got {channels}, {dense}")
        self.channels, self.kernel = int(channels), int(kernel)
        self.dense_widths = tuple(int(w) for w in dense)
        height, width, _ = self.in_shape
        self.out_hw = (height - kernel + 1, width - kernel + 1)
        n_flat = self.out_hw[0] * self.out_hw[1] * self.channels
        self.out_size = self.dense_widths[-1] if self.dense_widths else n_flat  # size of s̄
        self.dense = (MLP([n_flat, *self.dense_widths], "relu", layer_norm=False,
                          out_activation="relu") if self.dense_widths else None)

    def spec(self) -> dict:
        """The constructor's arguments (saved with a policy)."""
        return dict(in_shape=list(self.in_shape), channels=self.channels, kernel=self.kernel,
                    dense=list(self.dense_widths))

    def init(self, rng: np.random.Generator) -> dict:
        """Fresh float64 parameters: conv weights uniform(±sqrt(1/(k·k·C))), biases 0,
        then the dense layers' (:meth:`MLP.init`)."""
        k, c = self.kernel, self.in_shape[2]
        bound = np.sqrt(1.0 / (k * k * c))
        params = {"conv_W": rng.uniform(-bound, bound, (k, k, c, self.channels)),
                  "conv_b": np.zeros(self.channels)}
        if self.dense is not None:
            params.update(self.dense.init(rng))
        return params

    def _dense_params(self, params):
        return {key: value for key, value in params.items() if not key.startswith("conv_")}

    def forward(self, params: dict, x: np.ndarray):
        """s̄ for images ``x`` (B, H, W, C); returns ``(features (B, d), cache)``."""
        x = np.asarray(x)
        if x.ndim != 4 or x.shape[1:] != self.in_shape:
            raise ValueError(f"x must be images (B, {', '.join(map(str, self.in_shape))}), "
                             f"got shape {x.shape}")
        w = params["conv_W"]
        batch, kkc = x.shape[0], w.shape[0] * w.shape[1] * w.shape[2]
        cols = im2col(x.astype(w.dtype, copy=False), self.kernel).reshape(-1, kkc)
        u = cols @ w.reshape(kkc, self.channels)       # (B·H'·W', F): every pixel, every filter
        u += params["conv_b"]
        np.maximum(u, 0, out=u)                         # relu
        if self.dense is None:
            return u.reshape(batch, -1), ConvCache(cols, u, [])
        features, dense_cache = self.dense.forward(self._dense_params(params),
                                                   u.reshape(batch, -1))
        return features, ConvCache(cols, u, dense_cache)

    def predict(self, params: dict, x: np.ndarray) -> np.ndarray:
        """s̄ for one image (H, W, C) → (d,), or a batch (B, H, W, C) → (B, d)."""
        x = np.asarray(x)
        if x.ndim == 3:
            return self.forward(params, x[None])[0][0]
        return self.forward(params, x)[0]

    def backward(self, params: dict, cache: ConvCache, dy: np.ndarray, input_grad=False):
        """Gradients of a scalar loss given ``dy = ∂loss/∂s̄`` (B, d).

        Returns ``(grads, dx)``: ``grads`` keyed like ``params``; ``dx``
        (B, H, W, C) only with ``input_grad`` (else None: an encoder's input is an
        observation, nothing to learn there).
        """
        dense_grads, dflat = {}, dy
        if self.dense is not None:
            dense_grads, dflat = self.dense.backward(self._dense_params(params), cache.dense, dy)
        du = dflat.reshape(cache.u.shape) * (cache.u > 0)              # through the relu
        w = params["conv_W"]
        grads = {"conv_W": (cache.cols.T @ du).reshape(w.shape),       # ∂W = colsᵀ ∂u
                 "conv_b": du.sum(axis=0), **dense_grads}
        dx = None
        if input_grad:
            batch = dy.shape[0]
            dcols = du @ w.reshape(-1, self.channels).T                  # ∂cols = ∂u Wᵀ
            dx = col2im(dcols.reshape(batch, *self.out_hw, -1), self.kernel, self.in_shape)
        return {key: grads[key] for key in params}, dx

    def with_dense_layer(self, width: int) -> "ConvNet":
        """The same encoder with one more dense ReLU layer of ``width`` on top (the
        hidden layer of a distilled head, frozen into the encoder for CMA-ES)."""
        return ConvNet(self.in_shape, self.channels, self.kernel, (*self.dense_widths, width))
