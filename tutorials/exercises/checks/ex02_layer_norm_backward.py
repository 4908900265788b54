"""The check of ex02: dz, dgain, dshift against central finite differences of the forward
pass of layer norm, written out here."""

import numpy as np

from checking import assert_close_fd, numeric_gradient

NAME = "layer norm backward"
FUNCTIONS = ("layer_norm_backward",)
SEED = 1
CASES = ((4, 6), (1, 3), (9, 16))               # (batch, n)
EPS = 1e-5  # added to the variance, as in mini_drlcma.mlp


def forward(z, gain, shift):
    """Layer norm of each row: (h, ẑ, inv_std)."""
    mean = z.mean(axis=1, keepdims=True)
    inv_std = 1 / np.sqrt(((z - mean) ** 2).mean(axis=1, keepdims=True) + EPS)
    z_hat = (z - mean) * inv_std
    return z_hat * gain + shift, z_hat, inv_std


def compare(layer_norm_backward, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for batch, n in cases:
        z = rng.standard_normal((batch, n)) * 3
        gain, shift = rng.standard_normal(n), rng.standard_normal(n)
        dh = rng.standard_normal((batch, n))
        _, z_hat, inv_std = forward(z, gain, shift)
        loss = lambda: float(np.sum(dh * forward(z, gain, shift)[0]))  # noqa: E731
        dz, dgain, dshift = layer_norm_backward(dh, z_hat, inv_std, gain)
        assert_close_fd(dz, numeric_gradient(loss, z), "dz")
        assert_close_fd(dgain, numeric_gradient(loss, gain), "dgain")
        assert_close_fd(dshift, numeric_gradient(loss, shift), "dshift")
