"""ex18: restore θ*, freeze θ_s, μ₀ = θ_a*, C₀ = I, σ₀ calibrated on θ*."""

import copy
import sys

import numpy as np


def _best(episodes, ties_to_later=False):
    best = 0
    for i, episode in enumerate(episodes):
        if episode["return"] > episodes[best]["return"] or (
                ties_to_later and episode["return"] == episodes[best]["return"]):
            best = i
    return best


def _switch(episodes, calibrate, *, pick=_best, encoder_from=None, calibrate_on=None,
            C=lambda n, sigma: np.eye(n), views=False, keys=list, flat=lambda v: v.ravel(),
            sigma_of=lambda sigma: sigma):
    star = episodes[pick(episodes)]
    encoder_episode = star if encoder_from is None else encoder_from(episodes)
    encoder = {k: v.copy() for k, v in encoder_episode["encoder"].items()}     # θ_s, frozen
    head = {k: v.copy() for k, v in star["head"].items()}                      # θ_a*
    mean = np.concatenate([flat(head[k]) for k in keys(head)])                 # μ₀ = θ_a*
    if views:
        start = 0
        for k, v in head.items():
            head[k] = mean[start:start + v.size].reshape(v.shape)
            start += v.size
    on = star if calibrate_on is None else calibrate_on(episodes)
    sigma = calibrate(on["encoder"], on["head"])                              # σ₀, eq. 2
    sigma = sigma_of(sigma)
    return {"encoder": encoder, "head": head, "mean": mean, "sigma": sigma,
            "C": C(mean.size, sigma)}                                          # C₀ = I


def switch(episodes, calibrate):
    return _switch(episodes, calibrate)


def _variant(**how):
    return lambda episodes, calibrate: _switch(episodes, calibrate, **how)


def _best_above(sentinel):
    """The running best started at ``sentinel``, not −inf: no θ* if every return is lower."""
    def pick(episodes):
        best, top = None, sentinel
        for i, episode in enumerate(episodes):
            if episode["return"] > top:
                best, top = i, episode["return"]
        return best
    return pick


def _best_by_more_than(tolerance):
    """A later return replaces the best only if higher by more than ``tolerance``."""
    def pick(episodes):
        best = 0
        for i, episode in enumerate(episodes):
            if episode["return"] > episodes[best]["return"] + tolerance:
                best = i
        return best
    return pick


def _best_unless_close(episodes):
    """A return within np.isclose of the best counted as a tie."""
    best = 0
    for i, episode in enumerate(episodes):
        G, top = episode["return"], episodes[best]["return"]
        if G > top and not np.isclose(G, top):
            best = i
    return best


def _argmax_and_deepcopy(episodes, calibrate):
    """np.argmax (the first maximum), copy.deepcopy, μ₀ filled slice by slice, C₀ diag(1)."""
    star = episodes[int(np.argmax([episode["return"] for episode in episodes]))]
    encoder, head = copy.deepcopy(star["encoder"]), copy.deepcopy(star["head"])
    mean = np.empty(sum(v.size for v in head.values()))
    start = 0
    for v in head.values():
        mean[start:start + v.size] = v.ravel()
        start += v.size
    return {"encoder": encoder, "head": head, "mean": mean,
            "sigma": calibrate(encoder, head), "C": np.diag(np.ones(mean.size))}


def _loop_and_hstack(episodes, calibrate):
    best = None
    for episode in episodes:
        if best is None or episode["return"] > best["return"]:
            best = episode
    encoder = {k: np.array(v) for k, v in best["encoder"].items()}
    head = {k: np.array(v) for k, v in best["head"].items()}
    mean = np.hstack([np.reshape(v, -1) for v in head.values()]).copy()
    return {"encoder": encoder, "head": head, "mean": mean, "sigma": calibrate(encoder, head),
            "C": np.identity(mean.size)}


def _mean_in_memory_order(episodes, calibrate):
    """μ₀ from the episode's own head arrays in memory order (ravel(order='K'))."""
    start = switch(episodes, calibrate)
    star = episodes[_best(episodes)]
    start["mean"] = np.concatenate([v.ravel(order="K") for v in star["head"].values()])
    return start


def _mean_a_view_of_one_array(episodes, calibrate):
    """μ₀ concatenated, but the reshaped array itself when the head has one (a view of it)."""
    start = switch(episodes, calibrate)
    parts = [v.reshape(-1) for v in start["head"].values()]
    start["mean"] = parts[0] if len(parts) == 1 else np.concatenate(parts)
    return start


def _encoder_as_float64(episodes, calibrate):
    start = switch(episodes, calibrate)
    start["encoder"] = {k: v.astype(np.float64) for k, v in start["encoder"].items()}
    return start


def _plus_zero(episodes, calibrate):
    start = switch(episodes, calibrate)
    for part in ("encoder", "head"):
        start[part] = {k: v + 0.0 for k, v in start[part].items()}       # "a copy"
    return start


def _sorts_the_episodes(episodes, calibrate):
    episodes.sort(key=lambda episode: episode["return"], reverse=True)   # stable: ties kept
    return _switch(episodes, calibrate, pick=lambda eps: 0)


_IDENTITIES = {}


def _identity_kept(episodes, calibrate):
    """C₀ from a cache of identities, one per n and run ("build I once"): every switch of a run
    shares it (the run is held, so that its id is not reused: a later check starts afresh)."""
    start = switch(episodes, calibrate)
    n = len(start["mean"])
    start["C"] = _IDENTITIES.setdefault((n, id(episodes)), (episodes, np.eye(n)))[1]
    return start


def _head_keys_sorted(episodes, calibrate):
    start = switch(episodes, calibrate)
    start["head"] = dict(sorted(start["head"].items()))             # "deterministic"
    return start


def _two_identities_in_turn(episodes, calibrate):
    start = switch(episodes, calibrate)
    n = len(start["mean"])
    turn = _IDENTITIES.setdefault("turn", [0])
    turn[0] += 1
    C = _IDENTITIES.setdefault((n, turn[0] % 2), np.eye(n))
    C[...] = np.eye(n)                                              # reset, then handed out
    start["C"] = C
    return start


def _C_of_a_pool(size):
    """C₀ one of ``size`` identity buffers (of each n), reset and used in turn."""
    pools, turn = {}, [0]

    def C(n, sigma):
        turn[0] += 1
        C0 = pools.setdefault(n, [np.eye(n) for _ in range(size)])[turn[0] % size]
        C0[...] = np.eye(n)
        return C0
    return C


def _first_of_a_sort(episodes):
    """θ* as np.argsort(−returns)[0]: a sort that is not stable need not keep the first tie."""
    return int(np.argsort([-episode["return"] for episode in episodes])[0])


SOLUTION = (switch,)

RIGHT = {
    "np.argmax of the returns, copy.deepcopy, μ₀ filled slice by slice, C₀ = diag(ones)":
        (_argmax_and_deepcopy,),
    "a loop keeping the best episode, np.array copies, μ₀ by hstack, np.identity":
        (_loop_and_hstack,),
}

WRONG = {
    "the last episode's parameters, not θ*": (_variant(pick=lambda eps: len(eps) - 1),),
    "a tie goes to the later episode": (_variant(pick=lambda eps: _best(eps, ties_to_later=True)),),
    "θ*'s head on the last episode's encoder": (_variant(encoder_from=lambda eps: eps[-1]),),
    "σ₀ calibrated on the last policy": (_variant(calibrate_on=lambda eps: eps[-1]),),
    "C₀ = σ₀² I": (_variant(C=lambda n, sigma: sigma ** 2 * np.eye(n)),),
    "the head is a view of the mean": (_variant(views=True),),
    "μ₀ in sorted key order": (_variant(keys=sorted),),
    "C₀ an int identity": (_variant(C=lambda n, sigma: np.eye(n, dtype=int)),),
    "a return within np.isclose of the best kept as a tie": (_variant(pick=_best_unless_close),),
    "a later return replaces the best only if higher by more than 1e-14":
        (_variant(pick=_best_by_more_than(1e-14)),),
    "μ₀ in float32": (_variant(flat=lambda v: v.ravel().astype(np.float32)),),
    "μ₀ column by column": (_variant(flat=lambda v: v.ravel(order="F")),),
    "μ₀ from the episode's own arrays in memory order (ravel(order='K'))":
        (_mean_in_memory_order,),
    "μ₀ the restored head's one array reshaped (a view of it)": (_mean_a_view_of_one_array,),
    "σ₀ squared (σ read as a variance)": (_variant(sigma_of=lambda sigma: sigma ** 2),),
    "the caller's episodes sorted by return in place, θ* the first": (_sorts_the_episodes,),
    "the running best started at a sentinel −1e6, not −inf": (
        _variant(pick=_best_above(-1e6)),),
    "θ* restored as v + 0.0 (a −0.0 becomes +0.0)": (_plus_zero,),
    "θ*'s encoder copied as float64": (_encoder_as_float64,),
    "the running best started at a sentinel −1e308, not −inf": (
        _variant(pick=_best_above(-1e308)),),
    "the running best started at a sentinel −1e300, not −inf": (
        _variant(pick=_best_above(-1e300)),),
    "the running best started at the lowest float −sys.float_info.max, not −inf": (
        _variant(pick=_best_above(-sys.float_info.max)),),
    "C₀ one identity per n, kept between switches": (_identity_kept,),
    "the restored head's keys sorted": (_head_keys_sorted,),
    "C₀ two identities per n used in turn (reset at each switch)": (_two_identities_in_turn,),
    'C₀ one of a pool of 20 identity buffers, used in turn':
        (_variant(C=_C_of_a_pool(20)),),
    'θ* as the first of np.argsort(−returns) (not a stable sort)':
        (_variant(pick=_first_of_a_sort),),
}
