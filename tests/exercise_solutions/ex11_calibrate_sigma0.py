"""ex11: the eq. 2 loop until σ oscillates or the cap."""

import math
from collections import deque

import numpy as np


def _loop(head, head_params, features, delta, rng, sigma, alpha, max_steps, window, min_moves,
          *, use_window=True, swap=False, return_before=False, cap=True, sorted_keys=False,
          full_window=True, strict=False, more_than=False, paper_window=False,
          dtype=np.float64, tolerance=0.0, window_read=0, sigma_limit=math.inf,
          sigma_floor=0.0):
    if paper_window:                                # the paper's 10 and 4, not the arguments
        window, min_moves = 10, 4
    clean = head(head_params, features).astype(dtype)
    ups = []
    while (not cap or len(ups) < max_steps) and sigma_floor <= sigma <= sigma_limit:
        items = sorted(head_params.items()) if sorted_keys else head_params.items()
        noisy = {k: v + sigma * rng.standard_normal(v.shape) for k, v in items}
        diff = clean - head(noisy, features).astype(dtype)
        d = np.sqrt(np.mean(diff * diff))                           # [dB20 sec. 4.3]
        up = d < delta if strict else d <= delta + tolerance
        before = sigma
        sigma = sigma * alpha if up != swap else sigma / alpha      # [dB20 eq. 2]
        ups.append(bool(up))
        recent = ups[-(window + window_read):] if use_window else ups
        enough = min_moves + 1 if more_than else min_moves
        if ((len(recent) >= window or not full_window) and sum(recent) >= enough
                and len(recent) - sum(recent) >= enough):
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


def _defaults(**changed):
    """The loop with the stub's defaults changed: {name: its new default}."""
    defaults = dict(sigma=0.01, alpha=1.01, max_steps=3000, window=10, min_moves=4)

    def calibrate(head, head_params, features, delta, rng, **given):
        how = {**defaults, **changed, **given}
        return _loop(head, head_params, features, delta, rng, how["sigma"], how["alpha"],
                     how["max_steps"], how["window"], how["min_moves"])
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


def _perturbed_in_place(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                        max_steps=3000, window=10, min_moves=4):
    """θ_a + σ ξ added to the caller's arrays and subtracted back: rounding stays in θ_a."""
    clean, ups = head(head_params, features), []
    while len(ups) < max_steps:
        xi = {k: rng.standard_normal(v.shape) for k, v in head_params.items()}
        for k, v in head_params.items():
            v += sigma * xi[k]
        diff = clean - head(head_params, features)
        for k, v in head_params.items():
            v -= sigma * xi[k]
        ups.append(bool(np.sqrt(np.mean(diff * diff)) <= delta))
        sigma = sigma * alpha if ups[-1] else sigma / alpha
        if len(ups) >= window and min_moves <= sum(ups[-window:]) <= window - min_moves:
            break
    return sigma, len(ups)


def _cap_one_short(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                   max_steps=3000, window=10, min_moves=4):
    sigma, steps = _loop(head, head_params, features, delta, rng, sigma, alpha, max_steps - 1,
                         window, min_moves)
    return sigma, steps


def _steps_from_the_loop_variable(head, head_params, features, delta, rng, sigma=0.01,
                                  alpha=1.01, max_steps=3000, window=10, min_moves=4):
    """for step in range(max_steps), steps = step + 1: unbound when the cap is 0."""
    clean, ups = head(head_params, features), []
    for step in range(max_steps):
        noisy = {k: v + sigma * rng.standard_normal(v.shape) for k, v in head_params.items()}
        up = np.sqrt(np.mean((clean - head(noisy, features)) ** 2)) <= delta
        sigma = sigma * alpha if up else sigma / alpha
        ups.append(up)
        last = ups[-window:]
        if len(last) == window and min_moves <= sum(last) <= window - min_moves:
            break
    return sigma, step + 1


def _flat_draw_and_deque(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                         max_steps=3000, window=10, min_moves=4):
    """One draw of all of ξ per step, cut in the dict's order; the window as a deque."""
    sizes = [v.size for v in head_params.values()]
    clean, last = head(head_params, features), deque(maxlen=window)
    for step in range(1, max_steps + 1):
        xi = np.split(rng.normal(0.0, 1.0, sum(sizes)), np.cumsum(sizes)[:-1])
        noisy = {k: v + sigma * x.reshape(v.shape) for (k, v), x in zip(head_params.items(), xi)}
        d = np.linalg.norm(clean - head(noisy, features)) / np.sqrt(clean.size)
        last.append(d <= delta)
        sigma = sigma * alpha if last[-1] else sigma / alpha
        ups = sum(last)
        if len(last) == window and ups >= min_moves and window - ups >= min_moves:
            return sigma, step
    return sigma, max_steps


def _stop_test_first(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                     max_steps=3000, window=10, min_moves=4):
    """The stop test at the top of the loop, on the moves made so far."""
    clean, moves = head(head_params, features), []
    while True:
        recent = moves[-window:]
        if len(moves) == max_steps or (len(recent) == window and recent.count(1) >= min_moves
                                       and recent.count(-1) >= min_moves):
            return sigma, len(moves)
        noisy = {}
        for k, v in head_params.items():
            noisy[k] = v + sigma * rng.standard_normal(v.shape)
        diff = clean - head(noisy, features)
        move = 1 if math.sqrt(np.mean(diff ** 2)) <= delta else -1
        sigma *= alpha ** move
        moves.append(move)


SOLUTION = (calibrate_sigma,)

RIGHT = {
    "for loop; one flat ξ cut in dict order; the window a deque": (_flat_draw_and_deque,),
    "the stop test at the top of the loop; moves as ±1, σ α^move": (_stop_test_first,),
}

WRONG = {
    "eq. 2's directions swapped": (_variant(swap=True),),
    "oscillation counted over all moves, not the last 10": (_variant(use_window=False),),
    "returns σ before the last update": (_variant(return_before=True),),
    "no max_steps cap": (_variant(cap=False),),
    "one perturbation ξ reused for every step": (_one_perturbation,),
    "ξ drawn in sorted key order, not the dict's": (_variant(sorted_keys=True),),
    "the stop test before the window holds `window` moves": (_variant(full_window=False),),
    "d < δ (a distance equal to δ counted as too far)": (_variant(strict=True),),
    "the paper's window 10 and min_moves 4 hard-coded": (_variant(paper_window=True),),
    "θ_a perturbed in place and restored by subtraction": (_perturbed_in_place,),
    "stops one step before the cap": (_cap_one_short,),
    "steps counted by the for loop's variable (unbound at a cap of 0)":
        (_steps_from_the_loop_variable,),
    "more than min_moves increases and decreases (> instead of ≥)": (_variant(more_than=True),),
    "d from the actions cast to float32": (_variant(dtype=np.float32),),
    "d ≤ δ + 1e-12 (a tolerance)": (_variant(tolerance=1e-12),),
    "window's default changed to 20": (_defaults(window=20),),
    "window's default changed to 11": (_defaults(window=11),),
    "min_moves's default changed to 3": (_defaults(min_moves=3),),
    "α's default changed to 1.02": (_defaults(alpha=1.02),),
    "max_steps's default changed to 1000": (_defaults(max_steps=1000),),
    "the stop test reads the last window + 1 moves": (_variant(window_read=1),),
    "the stop test reads the last window − 1 moves": (_variant(window_read=-1),),
    "d ≤ δ + 1e-17 (a tolerance below the check's 1e-13 × d at σ = 0.01)":
        (_variant(tolerance=1e-17),),
    "the loop also stops once σ exceeds 1e12 (\"diverged\")": (_variant(sigma_limit=1e12),),
    'the loop also stops once σ exceeds 1e300 (an overflow guard)':
        (_variant(sigma_limit=1e300),),
    'the loop also stops once σ is below 1e-301 (an underflow guard)':
        (_variant(sigma_floor=1e-301),),
}
