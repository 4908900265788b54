"""Exercise 2 — the backward pass of layer normalisation.

Task: layer norm maps each row z of a (B, n) batch (B ≥ 1) to
ẑ = (z − mean z) / sqrt(var z + ε) and h = ẑ · gain + shift.
Given dh = ∂loss/∂h (B, n), ẑ (B, n), inv_std = 1/sqrt(var + ε) (B, 1) and
gain (n,), return (dz, dgain, dshift) with shapes (B, n), (n,), (n,).
Hint: ẑ depends on every element of its row through the mean and variance
(a constant row too, whose ẑ is 0). The gradients are linear in dh: keep
every value as it comes (dh may be 1e30 or 1e-30; no clipping, no small
values flushed to 0). Float32 may compute it, so the task's values stay in
float32's range: from 1e-30 to 1e30 in size.

Run ``python ex02_layer_norm_backward.py`` to check against central finite
differences of the forward pass written out in
``checks/ex02_layer_norm_backward.py`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np

EPS = 1e-5  # added to the variance, as in mini_drlcma.mlp


def layer_norm_backward(dh, z_hat, inv_std, gain):
    # ---- your code here: return dz, dgain, dshift ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex02_layer_norm_backward.py

    sys.exit(self_check("ex02_layer_norm_backward", layer_norm_backward))
