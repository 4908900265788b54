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
       in float64, the actions' dtype, and compares d ≤ δ with no tolerance
       (the check puts δ within 1e-13 × d of a d, at d of 1e-2 and of 1e-150)
    3. applies eq. 2:  σ ← α σ if d ≤ δ, else σ ← σ / α               [dB20 eq. 2]

and the loop stops as soon as the last ``window`` = 10 moves hold at least
``min_moves`` = 4 increases and at least 4 decreases (σ oscillates around
its target), or after ``max_steps`` steps (the cap), and on nothing else (σ
may grow to 1.1e307 on a target out of reach, or shrink to 5e-324, the
smallest float, on one too near; the task's σ stays finite and above 0).
Return ``(sigma, steps)``: the σ after the last update and the number of
steps taken (a cap of 0 takes no step: σ as it started, and 0). The stub's
defaults are the task's (the check calls without them too).

``head(params, features)`` maps a (B, d) batch to (B, N) actions; call it
only on the head's own parameters (once is enough: they do not change) and
on the perturbed ones, once per step (the check counts the calls: at most
two per step).

Run ``python ex11_calibrate_sigma0.py`` to check against the loop written out
in ``checks/ex11_calibrate_sigma0.py``, on a head where σ settles and on
targets it cannot reach (the cap).
"""

import sys

import numpy as np


def calibrate_sigma(head, head_params, features, delta, rng, sigma=0.01, alpha=1.01,
                    max_steps=3000, window=10, min_moves=4):
    # ---- your code here: return sigma, steps ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex11_calibrate_sigma0.py

    sys.exit(self_check("ex11_calibrate_sigma0", calibrate_sigma))
