"""ex01: z = x W + b, backward."""

import numpy as np


def dense_backward(x, W, dz):
    return x.T @ dz, dz.sum(axis=0), dz @ W.T     # (n_in, B) @ (B, n_out), (n_out,), (B, n_in)


def _in_float32(x, W, dz):
    x, W, dz = (a.astype(np.float32) for a in (x, W, dz))
    return x.T @ dz, dz.sum(axis=0), dz @ W.T


def _float32_cast_back(x, W, dz):
    return tuple(g.astype(np.float64) for g in _in_float32(x, W, dz))


def _dx_in_float32(x, W, dz):
    dx = dz.astype(np.float32) @ W.T.astype(np.float32)
    return x.T @ dz, dz.sum(axis=0), dx.astype(np.float64)


def _centred_in_float32(x, W, dz):
    """dW = x̄ ⊗ Σ dz + (x − x̄)ᵀ dz, the centred part in float32."""
    mean = x.mean(axis=0)
    centred = ((x - mean).astype(np.float32).T @ dz.astype(np.float32)).astype(np.float64)
    return np.outer(mean, dz.sum(axis=0)) + centred, dz.sum(axis=0), dz @ W.T


def _einsum(x, W, dz):
    return np.einsum("bi,bo->io", x, dz), np.einsum("bo->o", dz), np.einsum("bo,io->bi", dz, W)


def _sample_by_sample(x, W, dz):
    dW, db, dx = np.zeros_like(W), np.zeros(W.shape[1]), np.zeros_like(x)
    for i in range(len(x)):                       # each sample's outer product, summed
        dW += np.outer(x[i], dz[i])
        db += dz[i]
        dx[i] = W @ dz[i]
    return dW, db, dx


def _float32_for_large_batches(x, W, dz):
    """float32 "to save time" from 64 rows on, cast back."""
    if len(x) < 64:
        return dense_backward(x, W, dz)
    return tuple(g.astype(np.float64) for g in dense_backward(*(a.astype(np.float32)
                                                                for a in (x, W, dz))))


def _flushed(x, W, dz):
    grads = dense_backward(x, W, dz)
    for g in grads:
        g[np.abs(g) < 1e-20] = 0.0                                  # "denormal noise"
    return grads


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


def _summed_in_python(x, W, dz):
    """Each sample's outer product summed with Python's sum: the int 0 for an empty batch."""
    return (sum(np.outer(x[i], dz[i]) for i in range(len(x))),
            sum(dz[i] for i in range(len(x))), dz @ W.T)


SOLUTION = (dense_backward,)

RIGHT = {
    "np.einsum": (_einsum,),
    "sample by sample, outer products summed": (_sample_by_sample,),
}

WRONG = {
    "dW transposed (dzᵀ x)": (lambda x, W, dz: (dz.T @ x, dz.sum(axis=0), dz @ W.T),),
    "db averaged over the batch, not summed": (lambda x, W, dz: (x.T @ dz, dz.mean(axis=0), dz @ W.T),),
    "db summed over the wrong axis": (lambda x, W, dz: (x.T @ dz, dz.sum(axis=1), dz @ W.T),),
    "dx without the transpose (dz W)": (lambda x, W, dz: (x.T @ dz, dz.sum(axis=0), dz @ W),),
    "sign flipped": (lambda x, W, dz: (-(x.T @ dz), -dz.sum(axis=0), -(dz @ W.T)),),
    "db kept as (1, n_out)":
        (lambda x, W, dz: (x.T @ dz, dz.sum(axis=0, keepdims=True), dz @ W.T),),
    "dW and db divided by the batch size":
        (lambda x, W, dz: (x.T @ dz / len(x), dz.sum(axis=0) / len(x), dz @ W.T),),
    "dW as the outer product of the batch's sums":
        (lambda x, W, dz: (np.outer(x.sum(axis=0), dz.sum(axis=0)), dz.sum(axis=0), dz @ W.T),),
    "db squeezed (0-d for n_out = 1)": (lambda x, W, dz: (x.T @ dz, dz.sum(axis=0).squeeze(),
                                                          dz @ W.T),),
    "dW squeezed ((n_in,) for n_out = 1)": (lambda x, W, dz: ((x.T @ dz).squeeze(),
                                                              dz.sum(axis=0), dz @ W.T),),
    "dz clipped to ±1e3": (lambda x, W, dz: dense_backward(x, W, np.clip(dz, -1e3, 1e3)),),
    "computed in float32": (_in_float32,),
    "computed in float32, the gradients cast back to float64": (_float32_cast_back,),
    "dx in float32 (dz and W cast), cast back to float64": (_dx_in_float32,),
    "db summed in a float32 accumulator, cast back to float64":
        (lambda x, W, dz: (x.T @ dz, dz.sum(axis=0, dtype=np.float32).astype(np.float64),
                           dz @ W.T),),
    "dW as x's mean ⊗ Σ dz plus the centred part in float32": (_centred_in_float32,),
    "dx transposed (W dzᵀ, (n_in, B))": (lambda x, W, dz: (x.T @ dz, dz.sum(axis=0), W @ dz.T),),
    "float32 from a batch of 64 rows on, cast back": (_float32_for_large_batches,),
    "gradients below 1e-20 flushed to 0": (_flushed,),
    "gradients clipped at ±1e12":
        (lambda x, W, dz: tuple(np.clip(g, -1e12, 1e12) for g in dense_backward(x, W, dz)),),
    "gradients clipped at ±1e305":
        (lambda x, W, dz: tuple(np.clip(g, -1e305, 1e305) for g in dense_backward(x, W, dz)),),
    "gradients below 1e-305 flushed to 0":
        (lambda x, W, dz: tuple(np.where(np.abs(g) < 1e-305, 0.0, g) for g in dense_backward(x, W, dz)),),
    'the result kept by the identity of x, W and dz':
        (_kept_by_identity(dense_backward),),
    'subnormal gradients flushed to 0':
        (lambda x, W, dz: tuple(np.where(abs(g) < 2.2250738585072014e-308, 0.0, g) for g in dense_backward(x, W, dz)),),
    'gradients clipped at ±1e308':
        (lambda x, W, dz: tuple(np.clip(g, -1e308, 1e308) for g in dense_backward(x, W, dz)),),
    "dW and db summed with Python's sum (the int 0 for B = 0)":
        (_summed_in_python,),
}
