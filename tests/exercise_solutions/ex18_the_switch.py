"""ex18: restore θ*, freeze θ_s, μ₀ = θ_a*, C₀ = I, σ₀ calibrated on θ*."""

import numpy as np


def _best(episodes, ties_to_later=False):
    best = 0
    for i, episode in enumerate(episodes):
        if episode["return"] > episodes[best]["return"] or (
                ties_to_later and episode["return"] == episodes[best]["return"]):
            best = i
    return best


def _switch(episodes, calibrate, *, pick=_best, encoder_from=None, calibrate_on=None,
            C=lambda n, sigma: np.eye(n), views=False):
    star = episodes[pick(episodes)]
    encoder_episode = star if encoder_from is None else encoder_from(episodes)
    encoder = {k: v.copy() for k, v in encoder_episode["encoder"].items()}     # θ_s, frozen
    head = {k: v.copy() for k, v in star["head"].items()}                      # θ_a*
    mean = np.concatenate([v.ravel() for v in head.values()])                  # μ₀ = θ_a*
    if views:
        start = 0
        for k, v in head.items():
            head[k] = mean[start:start + v.size].reshape(v.shape)
            start += v.size
    on = star if calibrate_on is None else calibrate_on(episodes)
    sigma = calibrate(on["encoder"], on["head"])                              # σ₀, eq. 2
    return {"encoder": encoder, "head": head, "mean": mean, "sigma": sigma,
            "C": C(mean.size, sigma)}                                          # C₀ = I


def switch(episodes, calibrate):
    return _switch(episodes, calibrate)


def _variant(**how):
    return lambda episodes, calibrate: _switch(episodes, calibrate, **how)


SOLUTION = (switch,)

WRONG = {
    "the last episode's parameters, not θ*": (_variant(pick=lambda eps: len(eps) - 1),),
    "a tie goes to the later episode": (_variant(pick=lambda eps: _best(eps, ties_to_later=True)),),
    "θ*'s head on the last episode's encoder": (_variant(encoder_from=lambda eps: eps[-1]),),
    "σ₀ calibrated on the last policy": (_variant(calibrate_on=lambda eps: eps[-1]),),
    "C₀ = σ₀² I": (_variant(C=lambda n, sigma: sigma ** 2 * np.eye(n)),),
    "the head is a view of the mean": (_variant(views=True),),
}
