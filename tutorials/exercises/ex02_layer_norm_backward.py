"""Exercise 2 — the backward pass of layer normalisation.

Task: layer norm maps each row z of a (B, n) batch to
ẑ = (z − mean z) / sqrt(var z + ε) and h = ẑ · gain + shift.
Given dh = ∂loss/∂h (B, n), ẑ (B, n), inv_std = 1/sqrt(var + ε) (B, 1) and
gain (n,), return (dz, dgain, dshift) with shapes (B, n), (n,), (n,).
Hint: ẑ depends on every element of its row through the mean and variance.

Run ``python ex02_layer_norm_backward.py`` to check against
``mini_drlcma.mlp.layer_norm_backward``.
"""

import numpy as np

from checking import assert_close, run_check


def layer_norm_backward(dh, z_hat, inv_std, gain):
    # ---- your code here: return dz, dgain, dshift ----
    raise NotImplementedError


def check(fn=layer_norm_backward) -> bool:
    from mini_drlcma import mlp

    def compare():
        rng = np.random.default_rng(1)
        for batch, n in ((4, 6), (1, 3), (9, 16)):
            z = rng.standard_normal((batch, n)) * 3
            gain, shift = rng.standard_normal(n), rng.standard_normal(n)
            _, z_hat, inv_std = mlp.layer_norm(z, gain, shift)
            dh = rng.standard_normal((batch, n))
            expected = mlp.layer_norm_backward(dh, z_hat, inv_std, gain)
            for mine, ref, what in zip(fn(dh, z_hat, inv_std, gain), expected,
                                       ("dz", "dgain", "dshift")):
                assert_close(mine, ref, what)
    return run_check("layer norm backward", compare)


if __name__ == "__main__":
    check()
