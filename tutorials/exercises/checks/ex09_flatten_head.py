"""The check of ex09: the flat layout written out, copies both ways (a head of one array
too), the inputs left as they were (the head's template θ_a* and CMA-ES's vector are not the
functions' to change), a matrix held column by column (transposed, as ex04's), a 0-d array (a
scalar parameter, as ex04's), a float32 template unflattened from a float64 vector and a float64
template from a float32 vector (the pieces keep vec's dtype); new, writable arrays at every
call (a second call's results share no memory with the first's)."""

import numpy as np

from checking import assert_close, call_keeping_inputs, same_bits

NAME = "flatten and unflatten the head"
FUNCTIONS = ("flatten_head", "unflatten_head")
SEED = 9
CASES = ({"W0": (2, 3), "b0": (3,), "gain0": (3,), "W1": (3, 4), "b1": (4,)},
         {"W0": (3, 5), "b0": (5,)}, {"W0": (4, 3)},   # the heads' shapes, in their key order
         {"W0": (2, 3), "out_gain": ()})               # a scalar parameter, 0-d
TRANSPOSED = ("W1",)                            # held column by column: not C-contiguous
CALLS = 64                                      # later calls: no pool of buffers used in turn


def not_contiguous(a):
    """``a`` held column by column, as the transpose of a row-by-row array."""
    return np.ascontiguousarray(a.T).T


def layout_note(flat, params) -> str:
    """What the FAIL line adds when the flat vector is of another dtype than the head's, or
    holds another layout the check can name."""
    dtype = getattr(flat, "dtype", np.float64)
    if dtype != np.float64:
        return f" ({dtype}: the head's arrays are float64)"
    transposed = [k for k, v in params.items() if not v.flags.c_contiguous]
    others = {"the keys sorted, not in the dict's order":
                  [params[k].ravel() for k in sorted(params)],
              f"each array in memory order (ravel(order='K')): {transposed} held column by "
              "column, read row by row":
                  [v.ravel(order="K") for v in params.values()],
              "each array column by column, not row by row":
                  [v.ravel(order="F") for v in params.values()]}
    for what, pieces in others.items():
        other = np.concatenate(pieces)
        if np.shape(flat) == other.shape and np.allclose(flat, other, rtol=1e-9, atol=1e-12):
            return f" ({what})"
    return ""


def compare(flatten_head, unflatten_head, seed=SEED, cases=CASES, transposed=TRANSPOSED):
    rng = np.random.default_rng(seed)
    for shapes in cases:
        params = {k: rng.standard_normal(shape) for k, shape in shapes.items()}
        params = {k: not_contiguous(v) if k in transposed else v for k, v in params.items()}
        params[next(iter(params))][(0,) * len(shapes[next(iter(params))])] = -0.0  # kept by copies
        expected, pieces = [], {}
        for k in shapes:  # key order, each array row by row
            pieces[k] = (len(expected), len(expected) + params[k].size)
            expected.extend(params[k].ravel().tolist())
        flat = call_keeping_inputs(flatten_head, (params,), "params")
        assert_close(flat, np.array(expected), "flat vector" + layout_note(flat, params))
        assert same_bits(flat, np.array(expected)), \
            "flatten: the vector is not the head's bit for bit (a −0.0 became +0.0: do not add 0)"
        alone = " (the head's only array)" if len(shapes) == 1 else ""
        for k in shapes:
            assert not np.shares_memory(flat, params[k]), \
                f"flatten: the vector is a view of params[{k!r}]{alone}: return a new array"
        later = [call_keeping_inputs(flatten_head, (params,), "params", again=False)
                 for _ in range(CALLS)]
        assert not any(np.shares_memory(again, flat) for again in later), (
            f"flatten: a later call's vector (of {CALLS}) shares memory with the first's: return "
            "a new array at every call (no buffer kept)")
        flat[:] = 0.0   # the flat vector is CMA-ES's to change: the network must not change
        for k in shapes:
            assert_close(params[k].ravel(), np.array(expected[slice(*pieces[k])]),
                         f"params[{k!r}] after writing into flatten's vector (copy it)")
        vec = rng.standard_normal(len(expected))
        vec[0] = -0.0
        kept = vec.copy()
        mine = unflattened(unflatten_head, vec, params)
        assert list(mine) == list(shapes), "same keys, same order"
        vec += 1.0      # CMA-ES moves its vector in place: the head must not move with it
        for k, shape in shapes.items():
            assert isinstance(mine[k], np.ndarray), \
                (f"unflatten: {k!r} is a {type(mine[k]).__name__}, not an array"
                 + (" (a 0-d piece: v + 0.0 or v[()] gives a NumPy scalar, which cannot be "
                    "written in place; copy it with np.array or .copy())" if shape == () else ""))
            assert not np.shares_memory(mine[k], vec), f"unflatten: {k!r} is a view of vec"
            assert_close(mine[k], kept[slice(*pieces[k])].reshape(shape), k)
            assert same_bits(mine[k], kept[slice(*pieces[k])].reshape(shape)), \
                f"unflatten: {k!r} is not vec's piece bit for bit (a −0.0 became +0.0: copy, do " \
                "not add 0)"
        later = [unflattened(unflatten_head, kept + 2.0 + i, params, again=False)
                 for i in range(CALLS)]
        for k in shapes:
            assert mine[k].flags.writeable, (f"unflatten: {k!r} is read-only: a head's arrays "
                                             "are ordinary, writable arrays")
            assert not any(np.shares_memory(second[k], mine[k]) for second in later), (
                f"unflatten: {k!r} of a later call (of {CALLS}) shares memory with the first's: "
                "return new arrays at every call (no buffer kept between calls)")
            assert_close(mine[k], kept[slice(*pieces[k])].reshape(shapes[k]),
                         f"{k} of the first call, after a second")
        for vec_dtype, like_dtype in ((np.float64, np.float32), (np.float32, np.float64)):
            compare_dtypes(unflatten_head, kept.astype(vec_dtype), params, pieces, like_dtype)


def unflattened(unflatten_head, vec, like, again=True):
    """The answer's unflatten_head(vec, like) (``again``: called again on them changed in
    place too); a slice that fails on a float size means the size of a 0-d array was taken
    as np.prod(()), the float 1.0."""
    try:
        return call_keeping_inputs(unflatten_head, (vec, like), "vec like", again=again)
    except TypeError as err:
        scalars = [k for k, v in like.items() if np.ndim(v) == 0]
        if "slice indices" not in str(err) or not scalars:
            raise
        raise AssertionError(f"unflatten could not cut vec ({str(err).strip()}): like "
                             f"{scalars} is 0-d (a scalar parameter), whose size np.prod(()) "
                             "is the float 1.0: take the size as v.size") from None


def compare_dtypes(unflatten_head, vec, params, pieces, like_dtype):
    """unflatten of a vector on a template of another dtype (CMA-ES's float64 vector on a
    head of the agents' float32, a float32 vector on a float64 head): the pieces keep vec's
    dtype and values; the template gives only keys and shapes."""
    like = {k: v.astype(like_dtype) for k, v in params.items()}
    mine = unflattened(unflatten_head, vec.copy(), like)
    which = f"a {np.dtype(like_dtype)} like and a {vec.dtype} vec"
    for k, v in like.items():
        dtype = getattr(mine[k], "dtype", None)
        assert dtype == vec.dtype, (f"unflatten: {k!r} is {dtype} on {which}: keep vec's dtype "
                                    "(like gives only keys and shapes)")
        assert_close(mine[k], vec[slice(*pieces[k])].reshape(v.shape), f"{k} ({which})")
