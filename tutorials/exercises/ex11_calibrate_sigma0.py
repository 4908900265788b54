"""Exercise 11 — calibrating CMA-ES's initial step size σ₀ with the eq. 2 loop.

At the switch, σ₀ is chosen so that perturbing the head θ_a by σ₀ changes
the actions by the desired initial exploration ε₀ ([dB20] sec. 4.4): repeat
the parameter-noise rule of eq. 2 until σ settles. Task: write the loop.
Each step

    1. draws a perturbation θ̃_a = θ_a + σ ξ: for each array of ``head_params``,
       in the dict's own order (not sorted), ξ = rng.standard_normal(array.shape)
                                                                      [dB20 eq. 1]
    2. measures d = sqrt(mean over batch and action dims of
       (head(θ_a, features) − head(θ̃_a, features))²)                 [dB20 sec. 4.3]
    3. applies eq. 2:  σ ← α σ if d ≤ δ, else σ ← σ / α               [dB20 eq. 2]

and the loop stops as soon as the last ``window`` = 10 moves hold at least
``min_moves`` = 4 increases and at least 4 decreases (σ oscillates around its
target), or after ``max_steps`` steps (the cap). Return ``(sigma, steps)``:
the σ after the last update and the number of steps taken.

``head(params, features)`` maps a (B, d) batch to (B, N) actions; call it
only on the head's own and the perturbed parameters, once each per step
(the check counts the calls).

Run ``python ex11_calibrate_sigma0.py`` to check against the loop written out in
``check``, on a head where σ settles and on targets it cannot reach (the cap).
"""

import math
import sys

import numpy as np

from checking import assert_close, run_check


def calibrate_sigma(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                    max_steps=3000, window=10, min_moves=4):
    # ---- your code here: return sigma, steps ----
    raise NotImplementedError


def tiny_head(params, features):
    """h(s̄) = tanh(tanh(s̄ W0 + b0) W1 + b1): (B, d) → (B, N)."""
    return np.tanh(np.tanh(features @ params["W0"] + params["b0"]) @ params["W1"] + params["b1"])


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


def check(fn=calibrate_sigma) -> bool:
    def compare():
        rng = np.random.default_rng(11)
        d_in, hidden, n_act = 3, 5, 2
        params = {"W0": rng.standard_normal((d_in, hidden)), "b0": rng.standard_normal(hidden) * 0.1,
                  "W1": rng.standard_normal((hidden, n_act)), "b1": rng.standard_normal(n_act) * 0.1}
        features = rng.standard_normal((16, d_in))
        # (δ, σ start, α, cap): settles from below, settles from above, cap (δ out of reach),
        # cap with a short budget and a large α, and δ so small σ only shrinks
        for delta, sigma, alpha, cap in ((0.2, 0.01, 1.05, 3000), (0.1, 0.5, 1.01, 3000),
                                         (5.0, 0.01, 1.01, 150), (0.3, 0.01, 1.2, 7),
                                         (1e-9, 1.0, 1.1, 40)):
            seed = int(rng.integers(1 << 30))
            counted, calls = counting(tiny_head, 2 * cap + 1)
            mine = fn(counted, params, features, delta, np.random.default_rng(seed), sigma=sigma,
                      alpha=alpha, max_steps=cap)
            expected = reference(tiny_head, params, features, delta, np.random.default_rng(seed),
                                 sigma, alpha, cap, 10, 4)
            what = f"(δ = {delta}, σ start {sigma}, α = {alpha}, cap {cap})"
            assert len(mine) == 2, "return (sigma, steps)"
            assert mine[1] == expected[1], f"steps {what}: {mine[1]}, expected {expected[1]}"
            assert_close(mine[0], expected[0], f"sigma {what}")
            assert calls[0] <= 2 * expected[1] + 1, f"head called {calls[0]} times {what}"
    return run_check("σ₀ calibration loop", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
