"""The check of ex11: the σ₀ loop written out, on a head where σ settles (from far and from
near its target, with other windows), on targets it cannot reach (the cap), on a cap of 0
(no step), on a head whose actions ignore θ_a (every d = 0 = δ: d ≤ δ is an increase), and on
one step whose δ is 1e-13 above, and 1e-13 below, that step's d (float64 tells the sides apart,
with no tolerance; float32 rounds d by ~1e-7 and puts it on the other side of one of them),
also at σ = 1e-150 (no absolute tolerance), and on runs to the cap where σ reaches 1e28, and
1.1e307, and where it shrinks to 5e-324, the smallest float (no other stop)."""

import math

import numpy as np

from checking import assert_allclose, assert_close, one_line_cause

NAME = "σ₀ calibration loop"
FUNCTIONS = ("calibrate_sigma",)
SEED = 11


def tiny_head(params, features):
    """h(s̄) = tanh(tanh(s̄ W0 + b0) W1 + b1): (B, d) → (B, N)."""
    return np.tanh(np.tanh(features @ params["W0"] + params["b0"]) @ params["W1"] + params["b1"])


def linear_head(params, features):
    """h(s̄) = s̄ W0 + b0: at θ_a = 0 its actions are σ ξ-sized for any σ (1e-150 too)."""
    return features @ params["W0"] + params["b0"]


def loud_head(params, features):
    """1e290 × linear_head: at θ_a = 0, d ≫ δ = 1e-40 for every σ down to 5e-324 (σ ξ of a few
    subnormal spacings still moves the actions by ~1e-33): σ only shrinks."""
    return (features @ params["W0"] + params["b0"]) * 1e290


def quiet_head(params, features):
    """1e-290 × linear_head: at θ_a = 0, d ≤ δ = 1e30 for every finite σ: σ only grows."""
    return (features @ params["W0"] + params["b0"]) * 1e-290


def blind_head(params, features):
    """Actions that do not depend on θ_a: every distance is exactly 0."""
    return np.tanh(features[:, :2])


# (head, δ, σ start, α, cap, window, min_moves): settles from below, from above, cap (δ out
# of reach), cap with a short budget and a large α, δ so small σ only shrinks, σ starting
# where it settles (the window must fill before the stop test), other windows and
# min_moves, d = δ = 0 exactly (σ only grows), a cap of 0 (no step: σ as it started), and more
# settling runs (a window read one move too long or too short stops at another step in some)
CASES = ((tiny_head, 0.2, 0.01, 1.05, 3000, 10, 4), (tiny_head, 0.1, 0.5, 1.01, 3000, 10, 4),
         (tiny_head, 5.0, 0.01, 1.01, 150, 10, 4), (tiny_head, 0.3, 0.01, 1.2, 7, 10, 4),
         (tiny_head, 1e-9, 1.0, 1.1, 40, 10, 4), (tiny_head, 0.2, 0.13, 1.05, 3000, 10, 4),
         (tiny_head, 0.2, 0.01, 1.05, 3000, 6, 2), (tiny_head, 0.1, 0.5, 1.02, 3000, 14, 6),
         (blind_head, 0.0, 0.05, 1.1, 25, 10, 4), (tiny_head, 0.2, 0.01, 1.05, 0, 10, 4),
         (tiny_head, 0.25, 0.01, 1.05, 3000, 10, 4), (tiny_head, 0.3, 0.01, 1.1, 3000, 8, 3),
         (tiny_head, 0.15, 0.3, 1.1, 3000, 8, 3), (tiny_head, 0.3, 0.01, 1.05, 3000, 5, 2))
FAR = (tiny_head, 5.0, 0.01, 2.0, 100, 10, 4)  # last: to the cap, σ to 1e28 (no other stop)
# at θ_a = 0, σ only shrinks, by halves, to 2^−1074 = 5e-324, the smallest float (not to 0, where
# a move up and a move down look alike), or only grows, by doubles, from 2^900 to 2^1020 =
# 1.1e307 (its perturbations, σ ξ, stay finite): the cap the only stop
ENDS = ((loud_head, 1e-40, 2.0 ** -996, 2.0, 78, 10, 4),
        (quiet_head, 1e30, 2.0 ** 900, 2.0, 120, 10, 4))


def reference(head, head_params, features, delta, rng, sigma, alpha, max_steps, window,
              min_moves):
    """The loop as the task states it, with the distance summed out by hand."""
    clean = head(head_params, features)
    ups, steps = [], 0
    while steps < max_steps:
        noisy = {k: v + sigma * rng.standard_normal(v.shape) for k, v in head_params.items()}
        diff = clean - head(noisy, features)
        d = math.sqrt(float((diff ** 2).sum()) / diff.size)
        up = d <= delta
        sigma = sigma * alpha if up else sigma / alpha
        ups.append(up)
        steps += 1
        last = ups[-window:]
        if len(last) == window and sum(last) >= min_moves and window - sum(last) >= min_moves:
            break
    return sigma, steps


def counting(head, limit):
    """``head``, raising AssertionError once called more than ``limit`` times (a loop
    without its cap would run for ever)."""
    calls = [0]

    def counted(params, features):
        calls[0] += 1
        if calls[0] > limit:
            raise AssertionError(f"head called more than {limit} times: is the max_steps cap missing?")
        return head(params, features)
    return counted, calls


def compare(calibrate_sigma, seed=SEED, cases=CASES, far=FAR):
    rng = np.random.default_rng(seed)
    d_in, hidden, n_act = 3, 5, 2
    params = {"W0": rng.standard_normal((d_in, hidden)), "b0": rng.standard_normal(hidden) * 0.1,
              "W1": rng.standard_normal((hidden, n_act)), "b1": rng.standard_normal(n_act) * 0.1}
    features = rng.standard_normal((16, d_in))
    for case in cases:
        compare_run(calibrate_sigma, case, params, features, int(rng.integers(1 << 30)))
    for delta in (0.075, 0.425, 5.0):      # the defaults: two runs that settle, one to the cap
        run_seed = int(rng.integers(1 << 30))
        mine = calibrate_sigma(tiny_head, params, features, delta, np.random.default_rng(run_seed))
        expected = reference(tiny_head, params, features, delta, np.random.default_rng(run_seed),
                             0.01, 1.01, 3000, 10, 4)
        defaults = (f"δ = {delta}; sigma, alpha, max_steps, window, min_moves not given: the "
                    "defaults 0.01, 1.01, 3000, 10, 4")
        assert len(mine) == 2 and mine[1] == expected[1], \
            f"(sigma, steps) {tuple(mine)}, expected {expected} ({defaults})"
        assert_close(mine[0], expected[0], f"sigma ({defaults})")
    run_seed = int(rng.integers(1 << 30))       # one step's draws: δ on each side of its d
    at_zero = {"W0": np.zeros((d_in, n_act)), "b0": np.zeros(n_act)}
    for head, head_params, sigma in ((tiny_head, params, 0.01), (linear_head, at_zero, 1e-150)):
        for side, factor in (("above", 1 + 1e-13), ("below", 1 - 1e-13)):
            one_step_near_delta(calibrate_sigma, head, head_params, features, run_seed, sigma,
                                side, factor)
    compare_run(calibrate_sigma, far, params, features, int(rng.integers(1 << 30)))
    for case, where in zip(ENDS, ("σ only shrinks, down to 5e-324, the smallest float",
                                  "σ only grows, up to 1.1e307")):
        compare_run(calibrate_sigma, case, at_zero, features, int(rng.integers(1 << 30)),
                    f", {where}: no stop but the cap")


def compare_run(calibrate_sigma, case, params, features, run_seed, note=""):
    """One run of ``case`` (head, δ, σ start, α, cap, window, min_moves) from ``run_seed``;
    ``note``: what the FAIL line adds."""
    head, delta, sigma, alpha, cap, window, min_moves = case
    kept = {k: v.copy() for k, v in params.items()}
    counted, calls = counting(head, 2 * cap + 1)
    what = (f"(δ = {delta}, σ start {sigma:.3g}, α = {alpha}, cap {cap}, window {window}, "
            f"min_moves {min_moves}{', a head that ignores θ_a: d = δ' if delta == 0 else ''}"
            f"{', a cap of 0: no step, σ as it started' if cap == 0 else ''}{note})")
    try:
        mine = calibrate_sigma(counted, params, features, delta,
                               np.random.default_rng(run_seed), sigma=sigma, alpha=alpha,
                               max_steps=cap, window=window, min_moves=min_moves)
    except Exception as err:  # noqa: BLE001  the cap of 0 is told; the rest, as raised
        if cap or isinstance(err, AssertionError):
            raise
        raise AssertionError(f"calibrate_sigma raised {one_line_cause(err)} {what}: "
                             "return (σ start, 0)") from None
    for k, v in kept.items():
        assert np.array_equal(params[k], v), \
            f"head_params[{k!r}] changed in place {what}: perturb a copy, never θ_a itself"
    expected = reference(head, kept, features, delta, np.random.default_rng(run_seed),
                         sigma, alpha, cap, window, min_moves)
    assert len(mine) == 2, "return (sigma, steps)"
    assert mine[1] == expected[1], f"steps {what}: {mine[1]}, expected {expected[1]}"
    assert_close(mine[0], expected[0], f"sigma {what}")
    assert calls[0] <= 2 * expected[1] + 1, f"head called {calls[0]} times {what}"


def one_step_near_delta(calibrate_sigma, head, params, features, run_seed, sigma, side, factor):
    """A cap of one step from ``sigma`` whose δ is ``factor`` × that step's d: d ≤ δ (σ grows)
    when δ is above it, not when it is below (at σ = 1e-150, d and δ are about 1e-150: no
    absolute tolerance either)."""
    draws = np.random.default_rng(run_seed)              # the step's ξ, as the task draws them
    noisy = {k: v + sigma * draws.standard_normal(v.shape) for k, v in params.items()}
    diff = head(params, features) - head(noisy, features)
    delta = factor * math.sqrt(float((diff ** 2).sum()) / diff.size)
    expected = reference(head, params, features, delta, np.random.default_rng(run_seed),
                         sigma, 1.05, 1, 10, 4)
    mine = calibrate_sigma(head, params, features, delta, np.random.default_rng(run_seed),
                           sigma=sigma, alpha=1.05, max_steps=1)
    assert_allclose(mine[0], expected[0], 1e-9, 0.0,
                    f"sigma (one step from σ = {sigma:g}, δ 1e-13 × d {side} its d = {delta:.3g}: "
                    "d ≤ δ with no tolerance, d in float64 (float32 rounds it by ~1e-7))")
