"""ex02: layer norm backward."""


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


SOLUTION = (layer_norm_backward,)

WRONG = {
    "ẑ treated as (z − mean)·inv_std with mean and var constant": (_no_mean_or_variance_path,),
    "the variance's path left out": (_no_variance_path,),
    "gain forgotten in dẑ": (_gain_forgotten,),
    "row means taken over the batch axis": (_means_over_the_batch,),
    "dgain = Σ dh (ẑ forgotten)": (_dgain_without_z_hat,),
}
