"""ex15: a new policy (θ_s copied bit for bit, θ_a cut from the vector) and its greedy act."""

import numpy as np


def _cut(vec, like, copy=True):
    out, start = {}, 0
    for key, v in like.items():
        piece = vec[start:start + v.size].reshape(v.shape)
        out[key] = piece.copy() if copy else piece
        start += v.size
    return out


def with_head(policy, theta_a):
    return {"encoder": {k: v.copy() for k, v in policy["encoder"].items()},
            "head": _cut(theta_a, policy["head"])}


def act(policy, obs):
    s_bar = np.tanh(obs @ policy["encoder"]["W"] + policy["encoder"]["b"])    # g(o; θ_s)
    return (s_bar @ policy["head"]["W0"] + policy["head"]["b0"]).argmax(axis=1)


def _shares_the_encoder(policy, theta_a):
    return {"encoder": policy["encoder"], "head": _cut(theta_a, policy["head"])}


def _encoder_in_float64(policy, theta_a):
    return {"encoder": {k: v.astype(np.float64) for k, v in policy["encoder"].items()},
            "head": _cut(theta_a, policy["head"])}


def _head_views(policy, theta_a):
    return {"encoder": {k: v.copy() for k, v in policy["encoder"].items()},
            "head": _cut(theta_a, policy["head"], copy=False)}


def _writes_into_the_old_policy(policy, theta_a):
    for key, v in _cut(theta_a, policy["head"]).items():
        policy["head"][key][...] = v
    return {"encoder": {k: v.copy() for k, v in policy["encoder"].items()},
            "head": {k: v.copy() for k, v in policy["head"].items()}}


def _head_cast_to_float32(policy, theta_a):
    return with_head(policy, theta_a.astype(np.float32))


def _column_major_head(policy, theta_a):
    out, start = {}, 0
    for key, v in policy["head"].items():
        out[key] = theta_a[start:start + v.size].reshape(v.shape, order="F").copy()
        start += v.size
    return {"encoder": {k: v.copy() for k, v in policy["encoder"].items()}, "head": out}


SOLUTION = (with_head, act)

WRONG = {
    "the new policy shares θ_s's arrays (aliased)": (_shares_the_encoder, act),
    "θ_s cast to float64 (not bit-identical)": (_encoder_in_float64, act),
    "head arrays are views of the vector": (_head_views, act),
    "writes the new head into the given policy": (_writes_into_the_old_policy, act),
    "head cut column by column": (_column_major_head, act),
    "act: argmin": (with_head, lambda p, obs: (np.tanh(obs @ p["encoder"]["W"] + p["encoder"]["b"])
                                               @ p["head"]["W0"] + p["head"]["b0"]).argmin(axis=1)),
    "act: the encoder skipped (logits of the raw observation's features)":
        (with_head, lambda p, obs: (obs @ p["encoder"]["W"] @ p["head"]["W0"]
                                    + p["head"]["b0"]).argmax(axis=1)),
}
