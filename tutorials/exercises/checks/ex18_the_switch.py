"""The check of ex18: the switch written out, on a run whose best return is tied later, and on
one whose best beats an earlier return by 1e-12 only, and by one float spacing only (strictly
greater, no tolerance), on one whose returns are all below −1e308 (the best not the first), on
one whose returns are all below −1e307, and on one whose returns are all the lowest float (no
finite sentinel is low enough); heads whose keys are not in sorted order, θ*'s W0 held column
by column, a head of one array (held row by row, so that its reshape is a view); μ₀ sharing no
memory with θ*; the dtypes of μ₀ and C₀ (a new identity at every switch: a second switch after
CMA-ES changed the first's C still starts at I); the restored dicts in θ*'s key order; the
episodes left as they were (their order too)."""

import math
import sys

import numpy as np

from checking import assert_close, call_keeping_inputs, one_line_cause, same_bits

NAME = "the switch"
FUNCTIONS = ("switch",)
SEED = 18
TIED = (-30.0, -12.5, -4.25, -9.0, -4.25, -6.0)            # best: episode 2, tied by 4
NEAR = (-30.0, -4.25, -9.0, -4.25 + 1e-12, -4.25, -6.0)    # best: episode 3, by 1e-12
ULP = (-7.5, -2.0, math.nextafter(-2.0, math.inf), -2.0)  # best: episode 2, by one float spacing
LOWEST = -sys.float_info.max                               # the lowest finite float, −1.8e308
LOW = tuple(G / 30 * -LOWEST for G in TIED)                # best: episode 2, all below −1e307
# (n_obs, d, n_actions, the returns, the head's keys in order: "b0" first is not sorted; "W0"
# alone is a head without a bias)
MANY = tuple(float(G) for G in np.random.default_rng(12).integers(0, 5, 40))  # best: 2, tied
#                 later (a sort that is not stable, as np.argsort's default, puts a later one first)
LATER_SWITCHES = 63                                      # no pool of C buffers used in turn
CASES = ((2, 4, 3, TIED, ("W0", "b0")), (3, 3, 2, NEAR, ("b0", "W0")),
         (2, 3, 2, LOW, ("W0", "b0")), (2, 2, 2, (LOWEST,) * 3, ("b0", "W0")),
         (3, 2, 2, (-3.0, -1.5, -2.0), ("W0",)), (2, 3, 2, ULP, ("W0", "b0")),
         (2, 2, 3, (-1.7e308, -1.2e308, -1.5e308), ("b0", "W0")), (2, 2, 2, MANY, ("W0", "b0")))


def policy_actions(encoder, head, obs):
    """π(o) = tanh(tanh(o W + b) W0 + b0), b0 = 0 in a head without it: (B, n_obs) → (B, n_act)."""
    return np.tanh(np.tanh(obs @ encoder["W"] + encoder["b"]) @ head["W0"] + head.get("b0", 0.0))


def make_calibrate(obs, delta, calls):
    """The eq. 2 loop (ex11) on ``obs``, from σ = 0.01, a fixed seed, a cap of 500 steps;
    each call's (encoder, head) is recorded (copied) in ``calls``."""
    def calibrate(encoder, head):
        calls.append(({k: v.copy() for k, v in encoder.items()},
                      {k: v.copy() for k, v in head.items()}))
        rng, sigma, ups = np.random.default_rng(0), 0.01, []
        clean = policy_actions(encoder, head, obs)
        while len(ups) < 500:
            noisy = {k: v + sigma * rng.standard_normal(v.shape) for k, v in head.items()}
            d = math.sqrt(np.mean((clean - policy_actions(encoder, noisy, obs)) ** 2))
            ups.append(d <= delta)
            sigma = sigma * 1.01 if ups[-1] else sigma / 1.01          # [dB20 eq. 2]
            if len(ups) >= 10 and 4 <= sum(ups[-10:]) <= 6:
                break
        return sigma
    return calibrate


def not_contiguous(a):
    """``a`` held column by column, as the transpose of a row-by-row array."""
    return np.ascontiguousarray(a.T).T


def training_run(rng, n_obs, d, n_act, returns, order):
    """DRL episodes of these returns: the encoder changes each episode, the head (its keys
    in ``order``) is a perturbed one; the encoder's b is float32; θ*'s b and W0[0, 0] are −0.0.
    θ* is the first episode of
    the highest return; in a head
    of two arrays its W0 is held column by column (its memory order is not its row order); a
    head of one array stays row by row (a copy of it, reshaped, is a view of the copy)."""
    encoder = {"W": rng.standard_normal((n_obs, d)), "b": rng.standard_normal(d)}
    shapes = {"W0": (d, n_act), "b0": (n_act,)}
    head = {k: rng.standard_normal(shapes[k]) for k in order}
    run = []
    for G in returns:
        encoder = {k: (v + 0.3 * rng.standard_normal(v.shape)).astype(np.float32 if k == "b"
                                                                       else np.float64)
                   for k, v in encoder.items()}
        perturbed = {k: v + 0.5 * rng.standard_normal(v.shape) for k, v in head.items()}
        run.append({"return": G, "encoder": encoder, "head": perturbed})
    best = max(range(len(returns)), key=lambda i: returns[i])
    if len(order) > 1:
        run[best]["head"]["W0"] = not_contiguous(run[best]["head"]["W0"])
    run[best]["encoder"]["b"][0] = run[best]["head"]["W0"][0, 0] = -0.0   # a copy keeps the sign
    return run, best


def compare(switch, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for n_obs, d, n_act, returns, order in cases:
        run, best = training_run(rng, n_obs, d, n_act, returns, order)
        star = run[best]
        kept = [{k: {n: v.copy() for n, v in ep[k].items()} for k in ("encoder", "head")}
                for ep in run]
        calls = []
        obs = rng.standard_normal((20, n_obs))
        calibrate = make_calibrate(obs, 0.2, calls)
        low = f" (every return below −1e6, the highest {max(returns):g}: start the running best " \
            "at −inf or at the first episode, not at a sentinel)" if max(returns) < -1e6 else ""
        margin, near = returns[best] - max(returns[:best], default=-math.inf), ""
        if 0 < margin < 1e-9:       # the best beats an earlier return by a hair: still θ*
            near = f" (episode {best}'s return beats the earlier best by {margin:.2g} only: " \
                "strictly greater replaces, with no tolerance)"
        try:
            start = call_keeping_inputs(switch, (run, calibrate), "episodes calibrate",
                                        changes=("calibrate",), again=False)  # counts calls
        except Exception as err:  # noqa: BLE001  a sentinel above every return leaves no θ*
            if not low or isinstance(err, AssertionError):
                raise
            raise AssertionError(f"switch raised {one_line_cause(err)}{low}") from None
        n = sum(v.size for v in star["head"].values())
        mu0 = np.concatenate([kept[best]["head"][k].ravel() for k in order])   # the dict's order
        assert len(calls) == 1, f"call calibrate once, it was called {len(calls)} times"
        expected_sigma = make_calibrate(obs, 0.2, [])(kept[best]["encoder"], kept[best]["head"])
        for part in ("encoder", "head"):
            for k, v in kept[best][part].items():
                assert np.array_equal(calls[0][0 if part == "encoder" else 1][k], v), \
                    f"calibrate was not given θ*'s {part} (episode {best}){low}{near}"
                assert np.array_equal(start[part][k], v), \
                    f"{part}[{k!r}] is not θ*'s (episode {best}){low}{near}"
                assert np.asarray(start[part][k]).dtype == v.dtype, \
                    f"{part}[{k!r}] has dtype {np.asarray(start[part][k]).dtype}: a copy keeps " \
                    f"θ*'s {v.dtype}"
                assert same_bits(start[part][k], v), \
                    f"{part}[{k!r}] is not θ*'s bit for bit (a −0.0 became +0.0: copy, do not add 0)"
                assert not np.shares_memory(start[part][k], star[part][k]), \
                    f"{part}[{k!r}] aliases the episode's array: copy it"
        assert_close(start["sigma"], expected_sigma, "sigma0 (the eq. 2 loop on θ*)")
        assert np.shape(start["C"]) == (n, n) and np.array_equal(start["C"], np.eye(n)), \
            "C0 must be the (n, n) identity (CMA-ES updates the last one in place: build C0 at " \
            "every switch)"
        assert np.issubdtype(np.asarray(start["C"]).dtype, np.floating), \
            f"C0 has dtype {np.asarray(start['C']).dtype}: a float array (CMA-ES updates it in place)"
        assert np.asarray(start["mean"]).dtype == np.float64, \
            f"mean0 has dtype {np.asarray(start['mean']).dtype}: keep θ_a*'s float64"
        in_memory = np.concatenate([star["head"][k].ravel(order="K") for k in order])
        why = "; θ*'s W0 is held column by column: read it row by row, not in memory order " \
            "(ravel(order='K'))" if np.array_equal(start["mean"], in_memory) else ""
        assert_close(start["mean"], mu0, f"mean0 = θ_a* (head keys in order {order}, row by "
                                         f"row{why})")
        for k in order:
            for where, arrays in (("the restored", start["head"]), ("the episode's", star["head"])):
                view = " (a head of one array: its reshape is a view of it)" if len(order) == 1 else ""
                assert not np.shares_memory(start["mean"], arrays[k]), \
                    f"mean0 shares memory with {where} head[{k!r}]{view}: CMA-ES moves its " \
                    "mean in place, build mean0 as a new array"
        start["mean"] += 1.0          # CMA-ES moves its mean
        for k, v in kept[best]["head"].items():
            assert np.array_equal(start["head"][k], v), f"head[{k!r}] moved with the mean"
        for part in ("encoder", "head"):
            assert list(start[part]) == list(star[part]), (
                f"the restored {part}'s keys are {list(start[part])}: keep θ*'s order "
                f"{list(star[part])} (μ₀ and every later candidate are read in it)")
        runs = [start]
        for _ in range(LATER_SWITCHES):   # CMA-ES updates C in place: the next starts at I
            runs[-1]["C"] *= 2.0
            runs.append(switch(run, lambda encoder, head: 0.1))   # σ₀ told above: C only
            assert np.array_equal(runs[-1]["C"], np.eye(n)) and not any(
                np.shares_memory(runs[-1]["C"], earlier["C"]) for earlier in runs[:-1]), \
                "C0 of a later switch is not a new identity (it shares memory with an earlier " \
                "one's, which CMA-ES updated in place): build C0 at every switch"
