"""The check of ex02: dz, dgain, dshift against central finite differences of the forward
pass of layer norm, written out here, on rows whose variance is far above ε, on rows whose
variance is about ε or below it (where 1/sqrt(var + ε) is not 1/sqrt(var)) and on constant
rows (var = 0, ẑ = 0), and against the gradients written out, to 1e-6 of their largest value
(float32 meets it, an ε added to the given inv_std does not); and, the gradients being linear
in dh, on dh × 1e-30 and × 1e30 against the same differences so scaled (no clipping, no small
values flushed to 0)."""

import numpy as np

from checking import assert_allclose, assert_close_fd, call_keeping_inputs, numeric_gradient

NAME = "layer norm backward"
FUNCTIONS = ("layer_norm_backward",)
SEED = 1
EPS = 1e-5  # added to the variance, as in mini_drlcma.mlp
# (batch, n, scale of z): var ≈ 9 ≫ ε; var ≈ 1e-5 ≈ ε; var ≈ 1e-8 ≪ ε; a layer of width 1;
# 0: constant rows (each row one value, var = 0)
CASES = ((4, 6, 3.0), (1, 3, 3.0), (9, 16, 3.0), (5, 6, 3e-3), (3, 4, 1e-4), (4, 1, 3.0),
         (3, 5, 0.0))
SCALES = (1e-30, 1e30)        # dh × each, in the first case (within float32, which ex02 allows)


def forward(z, gain, shift):
    """Layer norm of each row: (h, ẑ, inv_std)."""
    mean = z.mean(axis=1, keepdims=True)
    inv_std = 1 / np.sqrt(((z - mean) ** 2).mean(axis=1, keepdims=True) + EPS)
    z_hat = (z - mean) * inv_std
    return z_hat * gain + shift, z_hat, inv_std


def closed_form(dh, z_hat, inv_std, gain):
    """The gradients written out: dz = inv_std (g − mean g − ẑ mean(g ẑ)) with g = dh · gain,
    each mean over the row; dgain = Σ_b dh ẑ; dshift = Σ_b dh."""
    g = dh * gain
    dz = inv_std * (g - g.mean(axis=1, keepdims=True)
                    - z_hat * (g * z_hat).mean(axis=1, keepdims=True))
    return dz, (dh * z_hat).sum(axis=0), dh.sum(axis=0)


def rows(scale):
    """What the FAIL line says of the case's rows."""
    if scale == 0:
        return " (constant rows: var = 0, ẑ = 0, and dz = inv_std (g − mean g), not 0)"
    if scale ** 2 > 100 * EPS:
        return ""
    return (f" (rows of z × {scale:g}: var ≈ {scale ** 2:.0e} against ε = {EPS:g}, where "
            "1/sqrt(var + ε) is not 1/sqrt(var))")


def compare(layer_norm_backward, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for i, (batch, n, scale) in enumerate(cases):
        z = rng.standard_normal((batch, n)) * scale if scale else \
            rng.standard_normal((batch, 1)) * np.ones(n)                 # constant rows
        gain, shift = rng.standard_normal(n), rng.standard_normal(n)
        dh = rng.standard_normal((batch, n))
        _, z_hat, inv_std = forward(z, gain, shift)
        loss = lambda: float(np.sum(dh * forward(z, gain, shift)[0]))  # noqa: E731
        dz, dgain, dshift = call_keeping_inputs(layer_norm_backward, (dh, z_hat, inv_std, gain),
                                                "dh z_hat inv_std gain")
        numeric = [numeric_gradient(loss, a) for a in (z, gain, shift)]
        for name, mine, fd in zip(("dz", "dgain", "dshift"), (dz, dgain, dshift), numeric):
            assert_close_fd(mine, fd, name + rows(scale))
        for name, mine, exact in zip(("dz", "dgain", "dshift"), (dz, dgain, dshift),
                                     closed_form(dh, z_hat, inv_std, gain)):
            size = float(np.abs(exact).max(initial=0.0))
            assert_allclose(mine, exact, 0.0, 1e-6 * size,
                            f"{name}{rows(scale)}, against the closed form (to 1e-6 of its largest "
                            "value, which float32 meets: inv_std as given, no ε of your own)")
        for k in SCALES if i == 0 else ():
            scaled = call_keeping_inputs(layer_norm_backward, (dh * k, z_hat, inv_std, gain),
                                         "dh z_hat inv_std gain")
            for name, mine, fd in zip(("dz", "dgain", "dshift"), scaled, numeric):
                assert_allclose(mine, fd * k, 1e-5, 1e-7 * k,
                                f"{name} for dh × {k:g} (linear in dh: no clipping, no small "
                                "values flushed to 0)")
