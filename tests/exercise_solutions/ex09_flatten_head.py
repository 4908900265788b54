"""ex09: θ_a ↔ one flat vector, copies both ways."""

import numpy as np


def flatten_head(params):
    return np.concatenate([v.ravel() for v in params.values()])     # a new array


def unflatten_head(vec, like):
    out, start = {}, 0
    for key, v in like.items():
        out[key] = vec[start:start + v.size].reshape(v.shape).copy()
        start += v.size
    return out


def _views(vec, like):
    out, start = {}, 0
    for key, v in like.items():
        out[key] = vec[start:start + v.size].reshape(v.shape)        # a view of vec
        start += v.size
    return out


def _sorted_keys(params):
    return np.concatenate([params[k].ravel() for k in sorted(params)])


def _unflatten_sorted(vec, like):
    return unflatten_head(vec, {k: like[k] for k in sorted(like)})


def _column_major(params):
    return np.concatenate([v.ravel(order="F") for v in params.values()])


def _memory_order(params):
    return np.concatenate([v.ravel(order="K") for v in params.values()])   # transposed: by columns


def _one_array_as_its_ravel(params):
    if len(params) == 1:
        return next(iter(params.values())).ravel()                  # nothing to concatenate: a view
    return flatten_head(params)


def _filled(params):
    flat, start = np.empty(sum(v.size for v in params.values())), 0
    for v in params.values():
        flat[start:start + v.size] = v.reshape(-1)
        start += v.size
    return flat


def _split_one_copy(vec, like):
    cuts = np.cumsum([v.size for v in like.values()])[:-1]
    pieces = np.split(np.array(vec), cuts)                           # views of one private copy
    return {key: piece.reshape(v.shape) for (key, v), piece in zip(like.items(), pieces)}


def _hstacked(params):
    return np.hstack([params[k].flatten() for k in params])


def _offsets_into_one_copy(vec, like):
    own, ends = np.copy(vec), np.cumsum([0] + [v.size for v in like.values()])
    return {key: own[ends[i]:ends[i + 1]].reshape(like[key].shape) for i, key in enumerate(like)}


def _written_into_like(vec, like):
    start = 0
    for v in like.values():
        v[...] = vec[start:start + v.size].reshape(v.shape)          # θ* itself overwritten
        start += v.size
    return like


def _cast_to_like(vec, like):
    out, start = {}, 0
    for key, v in like.items():
        out[key] = vec[start:start + v.size].reshape(v.shape).astype(v.dtype)  # float32 like
        start += v.size
    return out


def _sized_by_prod(vec, like):
    out, start = {}, 0
    for key, v in like.items():
        size = np.prod(v.shape)                                      # the float 1.0 for a 0-d array
        out[key] = vec[start:start + size].reshape(v.shape).copy()
        start += size
    return out


def _cast_to_float64(vec, like):
    out, start = {}, 0
    for key, v in like.items():
        out[key] = np.array(vec[start:start + v.size], dtype=np.float64).reshape(v.shape)
        start += v.size
    return out


def _vec_cleared_after(vec, like):
    head = unflatten_head(vec, like)
    vec[:] = 0.0                                                     # "consumed"
    return head


def _rebound_to_slices(vec, like):
    out, start = {k: v.copy() for k, v in like.items()}, 0
    for key in out:
        out[key] = vec[start:start + out[key].size].reshape(out[key].shape)   # the copy dropped
        start += out[key].size
    return out


def _copied_by_adding_zero(vec, like):
    out, start = {}, 0
    for key, v in like.items():
        out[key] = vec[start:start + v.size].reshape(v.shape) + 0.0   # a 0-d piece: a scalar
        start += v.size
    return out


def _read_only_pieces(vec, like):
    out = unflatten_head(vec, like)
    for v in out.values():
        v.setflags(write=False)                                     # "protected" copies
    return out


_KEPT = {}


def _one_unflatten_buffer(vec, like):
    """One buffer per size, reused by every call: copies of vec, but each call overwrites the
    pieces the previous one returned."""
    buffer = _KEPT.setdefault(("unflatten", vec.size, vec.dtype), np.empty(vec.size, vec.dtype))
    buffer[...] = vec
    return _views(buffer, like)


def _one_flatten_buffer(params):
    n = sum(v.size for v in params.values())
    dtype = np.result_type(*params.values())
    flat = _KEPT.setdefault(("flatten", n, dtype), np.empty(n, dtype))
    flat[...] = flatten_head(params)
    return flat


def _two_unflatten_buffers(vec, like):
    """Two buffers per size, used in turn: the third call overwrites the first's pieces."""
    turn = _KEPT.setdefault(("turn", vec.size), [0])
    turn[0] += 1
    buffer = _KEPT.setdefault(("two", vec.size, turn[0] % 2), np.empty(vec.size, vec.dtype))
    buffer[...] = vec
    return _views(buffer, like)


def _pool_of(size, function):
    """``function``'s arrays written into one of ``size`` buffers each, used in turn: the call
    ``size`` later overwrites what this one returned."""
    pools, turn = {}, [0]

    def answer(*args):
        turn[0] += 1
        fresh = function(*args)
        out = []
        for i, a in enumerate(fresh if isinstance(fresh, tuple) else (fresh,)):
            pool = pools.setdefault((i, a.shape), [np.empty(a.shape) for _ in range(size)])
            buffer = pool[turn[0] % size]
            buffer[...] = a
            out.append(buffer)
        return tuple(out) if isinstance(fresh, tuple) else out[0]
    return answer


SOLUTION = (flatten_head, unflatten_head)

RIGHT = {
    "a vector filled array by array; np.split of one copy of vec": (_filled, _split_one_copy),
    "np.hstack of flatten(); slices of one copy of vec, by offsets":
        (_hstacked, _offsets_into_one_copy),
}

WRONG = {
    "unflatten returns views of vec": (flatten_head, _views),
    "keys sorted instead of in dict order": (_sorted_keys, _unflatten_sorted),
    "arrays flattened column by column": (_column_major, unflatten_head),
    "unflatten with the keys sorted": (flatten_head, _unflatten_sorted),
    "unflatten writes vec into like and returns it": (flatten_head, _written_into_like),
    "unflatten clears vec after copying it": (flatten_head, _vec_cleared_after),
    "the flat vector in float32": (lambda params: flatten_head(params).astype(np.float32),
                                   unflatten_head),
    "copies of like's arrays, then rebound to slices of vec": (flatten_head, _rebound_to_slices),
    "each array in memory order (ravel(order='K'))": (_memory_order, unflatten_head),
    "a head of one array flattened to its ravel(), a view": (_one_array_as_its_ravel, unflatten_head),
    "unflatten casts each piece to like's dtype (float32 like: vec's digits lost)":
        (flatten_head, _cast_to_like),
    "unflatten sizes each piece by np.prod(v.shape) (the float 1.0 for a 0-d array)":
        (flatten_head, _sized_by_prod),
    "unflatten casts each piece to float64 (a float32 vec's dtype lost)":
        (flatten_head, _cast_to_float64),
    "unflatten copies by adding 0.0 (a 0-d piece comes back a NumPy scalar)":
        (flatten_head, _copied_by_adding_zero),
    "unflatten's pieces made read-only": (flatten_head, _read_only_pieces),
    "unflatten's pieces views of one buffer kept between calls":
        (flatten_head, _one_unflatten_buffer),
    "flatten's vector one buffer kept between calls": (_one_flatten_buffer, unflatten_head),
    "unflatten's pieces views of two buffers used in turn": (flatten_head, _two_unflatten_buffers),
    "flatten's vector one of a pool of 20 buffers, used in turn":
        (_pool_of(20, flatten_head), unflatten_head),
}
