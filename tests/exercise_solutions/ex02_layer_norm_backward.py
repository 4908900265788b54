"""ex02: layer norm backward."""

import numpy as np

EPS = 1e-5


def layer_norm_backward(dh, z_hat, inv_std, gain):
    dshift = dh.sum(axis=0)
    dgain = (dh * z_hat).sum(axis=0)
    dz_hat = dh * gain                                            # (B, n)
    dz = inv_std * (dz_hat - dz_hat.mean(axis=1, keepdims=True)
                    - z_hat * (dz_hat * z_hat).mean(axis=1, keepdims=True))
    return dz, dgain, dshift


def _no_mean_or_variance_path(dh, z_hat, inv_std, gain):
    dz, dgain, dshift = layer_norm_backward(dh, z_hat, inv_std, gain)
    return dh * gain * inv_std, dgain, dshift


def _no_variance_path(dh, z_hat, inv_std, gain):
    dz, dgain, dshift = layer_norm_backward(dh, z_hat, inv_std, gain)
    dz_hat = dh * gain
    return inv_std * (dz_hat - dz_hat.mean(axis=1, keepdims=True)), dgain, dshift


def _gain_forgotten(dh, z_hat, inv_std, gain):
    return layer_norm_backward(dh, z_hat, inv_std, 1.0 + 0 * gain)[0], \
        (dh * z_hat).sum(axis=0), dh.sum(axis=0)


def _means_over_the_batch(dh, z_hat, inv_std, gain):
    dz_hat = dh * gain
    dz = inv_std * (dz_hat - dz_hat.mean(axis=0, keepdims=True)
                    - z_hat * (dz_hat * z_hat).mean(axis=0, keepdims=True))
    return dz, (dh * z_hat).sum(axis=0), dh.sum(axis=0)


def _dgain_without_z_hat(dh, z_hat, inv_std, gain):
    dz, _, dshift = layer_norm_backward(dh, z_hat, inv_std, gain)
    return dz, dh.sum(axis=0), dshift


def _std_without_eps(dh, z_hat, inv_std, gain):
    dz, dgain, dshift = layer_norm_backward(dh, z_hat, inv_std, gain)
    std_without_eps = np.sqrt(1 / inv_std ** 2 - EPS)               # sqrt(var), not sqrt(var + ε)
    return dz / inv_std / std_without_eps, dgain, dshift


def _step_by_step(dh, z_hat, inv_std, gain, var_eps=lambda inv_std: 1 / inv_std ** 2):
    """The chain rule through ∂var and ∂mean; ``var_eps`` the var + ε it divides by."""
    n = dh.shape[1]
    centred = z_hat / inv_std                                        # z − mean z
    dz_hat = dh * gain
    dvar = -0.5 * (dz_hat * centred).sum(axis=1, keepdims=True) * var_eps(inv_std) ** -1.5
    dmean = -(dz_hat * inv_std).sum(axis=1, keepdims=True)   # no dvar term: Σ (z − mean) = 0
    dz = dz_hat * inv_std + dvar * 2 * centred / n + dmean / n
    return dz, (dh * z_hat).sum(axis=0), dh.sum(axis=0)


def _row_jacobians(dh, z_hat, inv_std, gain):
    n = dh.shape[1]
    dz = np.empty_like(dh)
    for row in range(len(dh)):          # ∂ẑ/∂z = inv_std (I − 1/n − ẑ ẑᵀ / n), symmetric
        jacobian = inv_std[row, 0] * (np.eye(n) - 1 / n - np.outer(z_hat[row], z_hat[row]) / n)
        dz[row] = jacobian @ (dh[row] * gain)
    return dz, np.einsum("bn,bn->n", dh, z_hat), np.einsum("bn->n", dh)


def _in_float32(dh, z_hat, inv_std, gain):
    dh, z_hat, inv_std, gain = (np.asarray(a, np.float32) for a in (dh, z_hat, inv_std, gain))
    return layer_norm_backward(dh, z_hat, inv_std, gain)


def _bessel(dh, z_hat, inv_std, gain):
    n = dh.shape[1]
    dz_hat = dh * gain
    dz = inv_std * (dz_hat - dz_hat.mean(axis=1, keepdims=True)
                    - z_hat * (dz_hat * z_hat).sum(axis=1, keepdims=True) / (n - 1))
    return dz, (dh * z_hat).sum(axis=0), dh.sum(axis=0)


def _no_mean_path(dh, z_hat, inv_std, gain):
    dz_hat = dh * gain
    dz = inv_std * (dz_hat - z_hat * (dz_hat * z_hat).mean(axis=1, keepdims=True))
    return dz, (dh * z_hat).sum(axis=0), dh.sum(axis=0)


def _gain_after_the_means(dh, z_hat, inv_std, gain):
    dz = gain * inv_std * (dh - dh.mean(axis=1, keepdims=True)
                           - z_hat * (dh * z_hat).mean(axis=1, keepdims=True))
    return dz, (dh * z_hat).sum(axis=0), dh.sum(axis=0)


def _dh_scaled_in_place(dh, z_hat, inv_std, gain):
    dgain, dshift = (dh * z_hat).sum(axis=0), dh.sum(axis=0)         # before dh changes
    dz_hat = dh
    dz_hat *= gain                                                   # dh itself is scaled
    dz = inv_std * (dz_hat - dz_hat.mean(axis=1, keepdims=True)
                    - z_hat * (dz_hat * z_hat).mean(axis=1, keepdims=True))
    return dz, dgain, dshift


def _constant_rows_zeroed(dh, z_hat, inv_std, gain):
    """A row with ẑ = 0 everywhere "has no gradient": its dz set to 0."""
    dz, dgain, dshift = layer_norm_backward(dh, z_hat, inv_std, gain)
    dz[np.all(z_hat == 0, axis=1)] = 0.0
    return dz, dgain, dshift


def _small_dz_flushed(dh, z_hat, inv_std, gain):
    dz, dgain, dshift = layer_norm_backward(dh, z_hat, inv_std, gain)
    dz[np.abs(dz) < 1e-8] = 0.0                                   # "numerical noise"
    return dz, dgain, dshift


def _kept_by_identity(function):
    """``function``, its results kept by the identity of its arguments (held, so that no id is
    reused; numbers by value): stale once the caller changes an array in place and calls again."""
    kept = {}

    def answer(*args, **kwargs):
        key = (*(a if type(a) in (int, float) else id(a) for a in args),
               *sorted(kwargs.items()))
        if key not in kept:
            kept[key] = (args, function(*args, **kwargs))
        return kept[key][1]
    return answer


def _own_epsilon(dh, z_hat, inv_std, gain):
    """1/(std + 1e-8) for the given inv_std, "a guard against dividing by 0"."""
    return layer_norm_backward(dh, z_hat, 1 / (1 / inv_std + 1e-8), gain)


SOLUTION = (layer_norm_backward,)

RIGHT = {
    "the chain rule step by step, through ∂var and ∂mean": (_step_by_step,),
    "each row's Jacobian ∂ẑ/∂z written out": (_row_jacobians,),
    "computed in float32": (_in_float32,),
}

WRONG = {
    "dgain and dshift squeezed (0-d for a layer of width 1)":
        (lambda *args: (lambda dz, dgain, dshift: (dz, dgain.squeeze(), dshift.squeeze()))(
            *layer_norm_backward(*args)),),
    "ẑ treated as (z − mean)·inv_std with mean and var constant": (_no_mean_or_variance_path,),
    "the variance's path left out": (_no_variance_path,),
    "gain forgotten in dẑ": (_gain_forgotten,),
    "row means taken over the batch axis": (_means_over_the_batch,),
    "dgain = Σ dh (ẑ forgotten)": (_dgain_without_z_hat,),
    "1/sqrt(var) for 1/sqrt(var + ε) in dz": (_std_without_eps,),
    "the variance's path through var, not var + ε":
        (lambda *a: _step_by_step(*a, var_eps=lambda inv_std: 1 / inv_std ** 2 - EPS),),
    "n − 1 (Bessel) in the variance's path": (_bessel,),
    "the mean's path left out": (_no_mean_path,),
    "gain applied after the row means": (_gain_after_the_means,),
    "dh scaled by the gain in place": (_dh_scaled_in_place,),
    "dz of a constant row (ẑ = 0) set to 0": (_constant_rows_zeroed,),
    "|dz| below 1e-8 flushed to 0": (_small_dz_flushed,),
    'the result kept by the identity of its inputs':
        (_kept_by_identity(layer_norm_backward),),
    'inv_std as 1/(std + 1e-8), an ε of its own':
        (_own_epsilon,),
}
