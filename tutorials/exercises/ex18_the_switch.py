"""Exercise 18 — the switch from DRL to CMA-ES, on a tiny problem.

At the switch ([dB20] sec. 4.4): restore θ* — ALL the network's parameters
(encoder θ_s and perturbed head θ̃_a) of the DRL episode with the highest
undiscounted return (a tie keeps the earlier episode) —, freeze the encoder,
and start CMA-ES's search distribution N(μ, σ² C) at ([dB20] eq. 1, which
writes σ C for the same distribution: σ here is a standard deviation)

    μ₀ = θ_a*  as one flat vector (head arrays in key order, row by row)
    C₀ = I     (n × n, n = the number of head parameters)
    σ₀ = calibrate(θ_s*, θ_a*): the eq. 2 loop run on θ*'s own policy        [dB20 eq. 2]

Task: ``switch(episodes, calibrate)`` where ``episodes`` is a list of dicts
{"return": G, "encoder": θ_s of that episode (dict), "head": θ̃_a played
(dict)} and ``calibrate(encoder, head) -> σ₀`` is given (call it once).
Return a dict {"encoder", "head", "mean", "sigma", "C"}: the encoder and head
of θ* as **copies**, and a mean that shares no memory with them (CMA-ES
moves its mean in place; the restored θ* must not move with it).

Run ``python ex18_the_switch.py`` to check against the switch written out in
``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import math
import sys

import numpy as np

from checking import assert_close, run_check


def switch(episodes, calibrate):
    # ---- your code here: return {"encoder", "head", "mean", "sigma", "C"} ----
    raise NotImplementedError


def policy_actions(encoder, head, obs):
    """π(o) = tanh(tanh(o W + b) W0 + b0): (B, n_obs) → (B, n_act)."""
    return np.tanh(np.tanh(obs @ encoder["W"] + encoder["b"]) @ head["W0"] + head["b0"])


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


def training_run(rng, n_obs, d, n_act):
    """Six DRL episodes: the encoder changes each episode, the head is a perturbed one.
    The best return is episode 2's; episode 4 ties it and must not win."""
    returns = [-30.0, -12.5, -4.25, -9.0, -4.25, -6.0]
    encoder = {"W": rng.standard_normal((n_obs, d)), "b": rng.standard_normal(d)}
    head = {"W0": rng.standard_normal((d, n_act)), "b0": rng.standard_normal(n_act)}
    run = []
    for G in returns:
        encoder = {k: v + 0.3 * rng.standard_normal(v.shape) for k, v in encoder.items()}
        perturbed = {k: v + 0.5 * rng.standard_normal(v.shape) for k, v in head.items()}
        run.append({"return": G, "encoder": encoder, "head": perturbed})
    return run, 2


def check(fn=switch) -> bool:
    def compare():
        rng = np.random.default_rng(18)
        for n_obs, d, n_act in ((2, 4, 3), (3, 3, 2)):
            run, best = training_run(rng, n_obs, d, n_act)
            star = run[best]
            kept = [{k: {n: v.copy() for n, v in ep[k].items()} for k in ("encoder", "head")}
                    for ep in run]
            calls = []
            obs = rng.standard_normal((20, n_obs))
            calibrate = make_calibrate(obs, 0.2, calls)
            start = fn(run, calibrate)
            n = d * n_act + n_act
            mu0 = np.concatenate([kept[best]["head"]["W0"].ravel(), kept[best]["head"]["b0"]])
            assert len(calls) == 1, f"call calibrate once, it was called {len(calls)} times"
            expected_sigma = make_calibrate(obs, 0.2, [])(kept[best]["encoder"], kept[best]["head"])
            for part in ("encoder", "head"):
                for k, v in kept[best][part].items():
                    assert np.array_equal(calls[0][0 if part == "encoder" else 1][k], v), \
                        f"calibrate was not given θ*'s {part} (episode {best})"
                    assert np.array_equal(start[part][k], v), f"{part}[{k!r}] is not θ*'s (episode {best})"
                    assert not np.shares_memory(start[part][k], star[part][k]), \
                        f"{part}[{k!r}] aliases the episode's array: copy it"
            assert_close(start["sigma"], expected_sigma, "sigma0 (the eq. 2 loop on θ*)")
            assert np.shape(start["C"]) == (n, n) and np.array_equal(start["C"], np.eye(n)), \
                "C0 must be the (n, n) identity"
            assert_close(start["mean"], mu0, "mean0 = θ_a* (key order, row by row)")
            start["mean"] += 1.0          # CMA-ES moves its mean
            for k, v in kept[best]["head"].items():
                assert np.array_equal(start["head"][k], v), f"head[{k!r}] moved with the mean"
    return run_check("the switch", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
