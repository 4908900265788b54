"""Exercise 15 — a policy from CMA-ES's flat θ_a, on the frozen encoder θ_s.

CMA-ES proposes the head as one vector; the policy is
π(o) = h(g(o; θ_s); θ_a) ([dB20] sec. 4.1), with the encoder θ_s frozen
after the switch (sec. 4.4). A policy here is a dict
{"encoder": θ_s (dict of arrays), "head": θ_a (dict of arrays)}. Task:

``with_head(policy, theta_a)`` — return a NEW policy whose encoder holds
**copies** of θ_s, bit-identical (same values, same dtype: float32 here),
and whose head, a dict with ``policy["head"]``'s keys in their order, is the
vector ``theta_a`` (N,) cut, in that order, each array row by row, into
**copies** shaped like ``policy["head"]``'s (float64, CMA-ES's vector's
dtype; the check gives no other; the head's arrays are W0 (d, K) and b0
(K,), both, in either order). The given policy must not change, and
nothing done later to the new policy or to the vector (CMA-ES changes it in
place) may reach the other.

``act(policy, obs)`` — the greedy actions argmax_a h(g(o; θ_s); θ_a)_a for a
batch obs (B, n_obs) (of equal maxima, the first, as np.argmax takes it; a
sort that is not stable need not put it first; equal means equal, with no
tolerance: two may be one float spacing apart at 5e-324; a head may have one
action): an array (B,) of np.argmax's integer type, np.intp (int64 on a
64-bit machine: a smaller type wraps past its range, int8 past 127 actions),
of shape (1,) for B = 1 too. Use ``encode`` and ``head_logits``; the logits
in the head's float64, its weights and its bias both (float32 would tie
actions 1e-9 apart), compared as they are (two may be 1e-17 apart near 0,
where exp of them, shifted by the max or not, is 1.0 for both). The features
are the float32 encoder's; two actions whose logits differ by no more than
float32's rounding of the features (~1e-7 of them) may go either way (the
check has no such tie: a sum of float32 products in another order, or in
float64, may differ in its last bit).

Run ``python ex15_frozen_encoder_policy.py`` to check against the layout and
the forward pass written out in ``checks/ex15_frozen_encoder_policy.py`` (exit
code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def encode(theta_s, obs):
    """g(o; θ_s) = tanh(o W + b): (B, n_obs) → (B, d)."""
    return np.tanh(obs @ theta_s["W"] + theta_s["b"])


def head_logits(theta_a, features):
    """h(s̄; θ_a) = s̄ W0 + b0: (B, d) → (B, n_actions)."""
    return features @ theta_a["W0"] + theta_a["b0"]


def with_head(policy, theta_a):
    # ---- your code here: return the new policy ----
    raise NotImplementedError


def act(policy, obs):
    # ---- your code here: return the (B,) greedy actions ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex15_frozen_encoder_policy.py

    sys.exit(self_check("ex15_frozen_encoder_policy", with_head, act))
