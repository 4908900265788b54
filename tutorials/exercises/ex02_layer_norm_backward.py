"""Exercise 2 — the backward pass of layer normalisation.

Task: layer norm maps each row z of a (B, n) batch to
ẑ = (z − mean z) / sqrt(var z + ε) and h = ẑ · gain + shift.
Given dh = ∂loss/∂h (B, n), ẑ (B, n), inv_std = 1/sqrt(var + ε) (B, 1) and
gain (n,), return (dz, dgain, dshift) with shapes (B, n), (n,), (n,).
Hint: ẑ depends on every element of its row through the mean and variance.

Run ``python ex02_layer_norm_backward.py`` to check against central finite
differences of the forward pass written out in ``check`` (exit code 0 on
PASS, 1 on FAIL).
"""

import sys

import numpy as np

from checking import assert_close_fd, numeric_gradient, run_check

EPS = 1e-5  # added to the variance, as in mini_drlcma.mlp


def layer_norm_backward(dh, z_hat, inv_std, gain):
    # ---- your code here: return dz, dgain, dshift ----
    raise NotImplementedError


def check(fn=layer_norm_backward) -> bool:
    def forward(z, gain, shift):
        mean = z.mean(axis=1, keepdims=True)
        inv_std = 1 / np.sqrt(((z - mean) ** 2).mean(axis=1, keepdims=True) + EPS)
        z_hat = (z - mean) * inv_std
        return z_hat * gain + shift, z_hat, inv_std

    def compare():
        rng = np.random.default_rng(1)
        for batch, n in ((4, 6), (1, 3), (9, 16)):
            z = rng.standard_normal((batch, n)) * 3
            gain, shift = rng.standard_normal(n), rng.standard_normal(n)
            dh = rng.standard_normal((batch, n))
            _, z_hat, inv_std = forward(z, gain, shift)
            loss = lambda: float(np.sum(dh * forward(z, gain, shift)[0]))  # noqa: E731
            dz, dgain, dshift = fn(dh, z_hat, inv_std, gain)
            assert_close_fd(dz, numeric_gradient(loss, z), "dz")
            assert_close_fd(dgain, numeric_gradient(loss, gain), "dgain")
            assert_close_fd(dshift, numeric_gradient(loss, shift), "dshift")
    return run_check("layer norm backward", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
