"""ex11: the eq. 2 loop until σ oscillates or the cap."""

import numpy as np


def _loop(head, head_params, features, delta, rng, sigma, alpha, max_steps, window, min_moves,
          *, use_window=True, swap=False, return_before=False, cap=True, sorted_keys=False):
    clean = head(head_params, features)
    ups = []
    while not cap or len(ups) < max_steps:
        items = sorted(head_params.items()) if sorted_keys else head_params.items()
        noisy = {k: v + sigma * rng.standard_normal(v.shape) for k, v in items}
        diff = clean - head(noisy, features)
        up = np.sqrt(np.mean(diff * diff)) <= delta                 # [dB20 sec. 4.3]
        before = sigma
        sigma = sigma * alpha if up != swap else sigma / alpha      # [dB20 eq. 2]
        ups.append(bool(up))
        recent = ups[-window:] if use_window else ups
        if (len(recent) >= window and sum(recent) >= min_moves
                and len(recent) - sum(recent) >= min_moves):
            break
    return (before if return_before else sigma), len(ups)


def calibrate_sigma(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                    max_steps=3000, window=10, min_moves=4):
    return _loop(head, head_params, features, delta, rng, sigma, alpha, max_steps, window,
                 min_moves)


def _variant(**how):
    def calibrate(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                  max_steps=3000, window=10, min_moves=4):
        return _loop(head, head_params, features, delta, rng, sigma, alpha, max_steps, window,
                     min_moves, **how)
    return calibrate


def _one_perturbation(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                      max_steps=3000, window=10, min_moves=4):
    """ξ drawn once and reused: only σ changes from step to step."""
    xi = {k: rng.standard_normal(v.shape) for k, v in head_params.items()}
    clean, ups = head(head_params, features), []
    while len(ups) < max_steps:
        diff = clean - head({k: v + sigma * xi[k] for k, v in head_params.items()}, features)
        ups.append(bool(np.sqrt(np.mean(diff * diff)) <= delta))
        sigma = sigma * alpha if ups[-1] else sigma / alpha
        if len(ups) >= window and min_moves <= sum(ups[-window:]) <= window - min_moves:
            break
    return sigma, len(ups)


SOLUTION = (calibrate_sigma,)

WRONG = {
    "eq. 2's directions swapped": (_variant(swap=True),),
    "oscillation counted over all moves, not the last 10": (_variant(use_window=False),),
    "returns σ before the last update": (_variant(return_before=True),),
    "no max_steps cap": (_variant(cap=False),),
    "one perturbation ξ reused for every step": (_one_perturbation,),
    "ξ drawn in sorted key order, not the dict's": (_variant(sorted_keys=True),),
}
