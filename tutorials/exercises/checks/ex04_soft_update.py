"""The check of ex04: the soft update against its formula, in place, the arrays paired by
key: the keys in a network's order (not sorted), online's in target's order and in
another, target's matrices not contiguous (so that writing into a ravel() or reshape() of
one writes into a copy), a 0-d array (a scalar parameter, which target[k][:] cannot index),
and τ from 1e-310 (subnormal; on a target at 0, where such a step shows, also steps of 1e-312
and of 1e-323, two spacings of the smallest float) to 1."""

import numpy as np

from checking import assert_close, call_keeping_inputs

NAME = "soft target update"
FUNCTIONS = ("soft_update",)
SEED = 3
CASES = (0.001, 0.5, 1.0, 1e-5, 1e-300,   # τ (1e-5, 1e-300: a small step is a step too)
         (1e-300, 1e-12), (1e-310, 1.0),   # (τ, θ's scale): steps of 1e-312, τ subnormal,
         (1e-300, 1e-23))                  # steps of 1e-323 (two spacings of the smallest)
SHAPES = {"W0": (3, 4), "b0": (4,), "W1": (4, 2), "b1": (2,),   # a network's key order
          "out_gain": ()}                                          # a scalar parameter, 0-d


def not_contiguous(a):
    """``a`` held column by column, as the transpose of a row-by-row array."""
    return np.ascontiguousarray(a.T).T


def networks(rng, shapes, online_keys, at_zero=False):
    """(target, online): target's keys in the order of ``shapes``, online's in ``online_keys``;
    ``at_zero``: target all 0 (so that a step of τ = 1e-300 shows: beside 1, τ θ rounds away)."""
    target = {k: np.zeros(shape) if at_zero else rng.standard_normal(shape)
              for k, shape in shapes.items()}
    target = {k: not_contiguous(v) if v.ndim == 2 else v for k, v in target.items()}
    return target, {k: rng.standard_normal(shapes[k]) for k in online_keys}


def updated(soft_update, target, online, tau):
    """The answer run on (target, online, τ); a broadcast error in it means that arrays of
    two keys were combined, an index error that a 0-d array was sliced."""
    try:
        returned = call_keeping_inputs(soft_update, (target, online, tau), "target online tau",
                                       changes=("target",))
        assert returned is None, (f"soft_update returns a {type(returned).__name__}: update "
                                  "target in place and return nothing (None)")
    except IndexError as err:
        scalars = [k for k, v in target.items() if np.ndim(v) == 0]
        if not scalars:
            raise
        raise AssertionError(f"an array could not be indexed ({str(err).strip()}): target "
                             f"{scalars} is 0-d (a scalar parameter), which [:] cannot index: "
                             "write with target[k][...] = or t *= ..., t += ...") from None
    except ValueError as err:
        if "broadcast" not in str(err):
            raise
        raise AssertionError(f"arrays of different shapes were combined ({str(err).strip()}): "
                             "pair target[k] with online[k] by key, not by position") from None


def assert_every_array_moved(target, before, tau):
    """FAIL naming the arrays of target left as they were; if those are just the ones that
    are not contiguous, why."""
    still = [k for k in target if np.array_equal(target[k], before[k])]
    if still and len(still) < len(target) and \
            not any(target[k].flags.c_contiguous for k in still):
        raise AssertionError(f"target {still} did not change, the other arrays did: these are "
                             "not contiguous (transposed), and ravel() or reshape() of such an "
                             "array is a copy: write into target[k] itself")
    assert not still, f"target {still} did not change (τ = {tau:g}: a small step is a step too)"


def compare(soft_update, seed=SEED, cases=CASES, shapes=SHAPES):
    rng = np.random.default_rng(seed)
    for case in cases:
        tau, theta_scale = case if isinstance(case, tuple) else (case, 1.0)
        for online_keys in (list(shapes), list(shapes)[::-1]):
            target, online = networks(rng, shapes, online_keys, at_zero=tau < 1e-100)
            if theta_scale < 1e-20:                       # |θ| ≥ its scale: no step rounds to 0
                online = {k: np.copysign(1 + abs(v), v) for k, v in online.items()}
            online = {k: v * theta_scale for k, v in online.items()}
            before, arrays = {k: v.copy() for k, v in target.items()}, dict(target)
            updated(soft_update, target, online, tau)
            for k in shapes:
                assert target[k] is arrays[k], "update the arrays in place"
            if tau > 0:
                assert_every_array_moved(target, before, tau)
            order = "" if online_keys == list(target) else \
                ", online's keys in another order than target's: pair the arrays by key"
            scale = tau if tau < 1e-100 else 1.0          # τ θ of 1e-300 compared as θ
            for k in shapes:
                expected = tau * online[k] + (1 - tau) * before[k]
                assert_close(target[k] / scale, expected / scale,
                             f"target[{k!r}] (τ = {tau}{order})")
