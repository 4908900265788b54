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


SOLUTION = (flatten_head, unflatten_head)

WRONG = {
    "unflatten returns views of vec": (flatten_head, _views),
    "keys sorted instead of in dict order": (_sorted_keys, _unflatten_sorted),
    "arrays flattened column by column": (_column_major, unflatten_head),
    "unflatten with the keys sorted": (flatten_head, _unflatten_sorted),
}
