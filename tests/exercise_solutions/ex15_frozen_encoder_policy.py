"""ex15: a new policy (θ_s copied bit for bit, θ_a cut from the vector) and its greedy act."""

import copy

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


def _sorted_keys(policy, theta_a):
    head, start = {}, 0
    for key in sorted(policy["head"]):
        v = policy["head"][key]
        head[key] = theta_a[start:start + v.size].reshape(v.shape).copy()
        start += v.size
    return {"encoder": {k: v.copy() for k, v in policy["encoder"].items()}, "head": head}


def _float_actions(policy, obs):
    actions = np.zeros(len(obs))                                      # float64
    actions[:] = act(policy, obs)
    return actions


def _offsets_and_astype(policy, theta_a):
    sizes = [v.size for v in policy["head"].values()]
    ends = np.cumsum(sizes)
    head = {key: np.array(theta_a[end - size:end], dtype=np.float64).reshape(v.shape)
            for (key, v), size, end in zip(policy["head"].items(), sizes, ends)}
    encoder = {k: np.array(v, copy=True) for k, v in policy["encoder"].items()}
    return {"encoder": encoder, "head": head}


def _logits(policy, obs):
    s_bar = np.tanh(obs @ policy["encoder"]["W"] + policy["encoder"]["b"])
    return s_bar @ policy["head"]["W0"] + policy["head"]["b0"]


def _act_astype(policy, obs):
    logits = _logits(policy, obs)
    return np.argmax(logits, axis=1).astype(np.int64)


def _act_head_in_float32(policy, obs):
    features = np.tanh(obs @ policy["encoder"]["W"] + policy["encoder"]["b"])       # float32
    head = {k: v.astype(features.dtype) for k, v in policy["head"].items()}
    return np.argmax(features @ head["W0"] + head["b0"], axis=1)


def _act_weights_in_float32(policy, obs):
    features = np.tanh(obs @ policy["encoder"]["W"] + policy["encoder"]["b"])       # float32
    logits = features @ policy["head"]["W0"].astype(np.float32) + policy["head"]["b0"]
    return np.argmax(logits, axis=1)


def _act_shifted_softmax(policy, obs):
    logits = _logits(policy, obs)
    e = np.exp(logits - logits.max(axis=1, keepdims=True))          # [0, 1e-17]: 1.0 both
    return np.argmax(e / e.sum(axis=1, keepdims=True), axis=1)


def _deepcopy_and_split(policy, theta_a):
    """One private copy of θ_a, split into views of it (they share memory with each other,
    not with the caller's vector)."""
    own = theta_a.copy()
    pieces = np.split(own, np.cumsum([v.size for v in policy["head"].values()])[:-1])
    head = {key: piece.reshape(v.shape) for (key, v), piece in zip(policy["head"].items(), pieces)}
    return {"encoder": copy.deepcopy(policy["encoder"]), "head": head}


def _act_row_by_row(policy, obs):
    logits = _logits(policy, obs)
    return np.array([int(np.argmax(row)) for row in logits])


_FEATURES = {}


def _act_with_features_kept(policy, obs):
    """The features of an observation batch kept by the batch's id ("the encoder is frozen")."""
    encoder, head = policy["encoder"], policy["head"]
    features = _FEATURES.setdefault(id(obs), np.tanh(obs @ encoder["W"] + encoder["b"]))
    return (features @ head["W0"] + head["b0"]).argmax(axis=1)


def _encoder_kept_in_the_policy(policy, theta_a):
    """One copy of θ_s stored in the given policy and shared by every new one."""
    frozen = policy.setdefault("_frozen", {k: v.copy() for k, v in policy["encoder"].items()})
    return {"encoder": frozen, "head": with_head(policy, theta_a)["head"]}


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

def _tied_within_1e_320(policy, obs):
    s_bar = np.tanh(obs @ policy["encoder"]["W"] + policy["encoder"]["b"])
    logits = s_bar @ policy["head"]["W0"] + policy["head"]["b0"]
    return (logits >= logits.max(axis=1, keepdims=True) - 1e-320).argmax(axis=1)


SOLUTION = (with_head, act)

RIGHT = {
    "offsets by cumsum, np.array(..., float64) copies; actions astype(int64)":
        (_offsets_and_astype, _act_astype),
    "copy.deepcopy of θ_s, np.split views of one private copy; actions row by row":
        (_deepcopy_and_split, _act_row_by_row),
    "the encoder on the observations cast to float64 (its features in float64, the task lets "
    "ties within float32's rounding go either way)":
        (with_head, lambda policy, obs: act(policy, np.asarray(obs, dtype=np.float64))),
}

WRONG = {
    "θ_s copied as v + np.float32(0) (a −0.0 becomes +0.0)":
        (lambda policy, theta_a: (lambda new: {**new, "encoder": {
            k: v + np.float32(0) for k, v in policy["encoder"].items()}})(with_head(policy, theta_a)),
         act),
    "the new head's dict in sorted key order (each array cut right)":
        (lambda policy, theta_a: (lambda new: {"encoder": new["encoder"], "head": dict(
            sorted(new["head"].items()))})(with_head(policy, theta_a)), act),
    "the new policy shares θ_s's arrays (aliased)": (_shares_the_encoder, act),
    "θ_s cast to float64 (not bit-identical)": (_encoder_in_float64, act),
    "head arrays are views of the vector": (_head_views, act),
    "act: the first of np.argsort(−logits) (its default sort is not stable)":
        (with_head, lambda policy, obs: np.argsort(-_logits(policy, obs), axis=1)[:, 0]),
    "act's actions as int8 (compact: wraps past 127 actions)":
        (with_head, lambda policy, obs: act(policy, obs).astype(np.int8)),
    "writes the new head into the given policy": (_writes_into_the_old_policy, act),
    "head cut column by column": (_column_major_head, act),
    "act: argmin": (with_head, lambda p, obs: (np.tanh(obs @ p["encoder"]["W"] + p["encoder"]["b"])
                                               @ p["head"]["W0"] + p["head"]["b0"]).argmin(axis=1)),
    "act: the encoder skipped (logits of the raw observation's features)":
        (with_head, lambda p, obs: (obs @ p["encoder"]["W"] @ p["head"]["W0"]
                                    + p["head"]["b0"]).argmax(axis=1)),
    "head cut in sorted key order, not the dict's": (_sorted_keys, act),
    "head cast to θ_s's float32": (_head_cast_to_float32, act),
    "act returns a float array": (with_head, _float_actions),
    "act returns a list": (with_head, lambda p, obs: [int(a) for a in act(p, obs)]),
    "act: np.squeeze of the actions (0-d for B = 1)":
        (with_head, lambda p, obs: np.squeeze(act(p, obs))),
    "act: the head cast to the encoder's float32 (near-ties flip)": (with_head, _act_head_in_float32),
    "act: W0 cast to float32 for the matmul, b0 added in float64 (near-ties by the weights flip)":
        (with_head, _act_weights_in_float32),
    "act: argmax of the softmax shifted by the row's max (logits 1e-17 apart near 0 tie)":
        (with_head, _act_shifted_softmax),
    "act: the first logit within 1e-18 of the row's max (a tolerance on ties)":
        (with_head, lambda policy, obs: (lambda z: np.argmax(
            z >= z.max(axis=1, keepdims=True) - 1e-18, axis=1))(_logits(policy, obs))),
    "act: the logits squeezed (a head of one action loses its axis)":
        (with_head,
         lambda policy, obs: np.atleast_1d(np.argmax(np.squeeze(_logits(policy, obs)), axis=-1))),
    "act: the features kept by the observations' id": (with_head, _act_with_features_kept),
    "with_head: one copy of θ_s kept in the given policy, shared":
        (_encoder_kept_in_the_policy, act),
    'act: equal maxima within 1e-320 (a tolerance on ties)':
        (with_head, _tied_within_1e_320),
    'act: the actions kept by the identity of the policy and obs':
        (with_head, _kept_by_identity(act)),
}
