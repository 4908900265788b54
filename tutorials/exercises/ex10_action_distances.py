"""Exercise 10 — the two action-space distances d(π, π̃) of [dB20] sec. 4.3.

Task: the eq. 2 rule compares a distance between the policy π and its
perturbed copy π̃ with a threshold δ. Write both distances, measured on a
batch of B observations:

    DDPG:  d = sqrt( (1/N) Σ_{j=1..N} mean_b (π(o_b)_j − π̃(o_b)_j)² )     [dB20 sec. 4.3]
           — the root of the mean over the batch AND the N action dimensions;
           ``actions`` and ``perturbed_actions`` are (B, N).
    DQN:   d = (1/B) Σ_b [argmax_a π(o_b)_a ≠ argmax_a π̃(o_b)_a]          [dB20 sec. 4.3]
           — the fraction of observations whose greedy action changes;
           ``logits`` and ``perturbed_logits`` are (B, n_actions).

Both return a Python float. (δ is then σ_a = 0.2 for DDPG, the ε-greedy
fraction ε = 0.1 for DQN.)

Run ``python ex10_action_distances.py`` to check against both distances
computed element by element in ``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import math
import sys

import numpy as np

from checking import assert_close, run_check


def ddpg_distance(actions, perturbed_actions):
    # ---- your code here ----
    raise NotImplementedError


def dqn_distance(logits, perturbed_logits):
    # ---- your code here ----
    raise NotImplementedError


def reference_ddpg(a, a_tilde):
    """The root of the mean squared difference, one element at a time."""
    batch, n = a.shape
    total = 0.0
    for b in range(batch):
        for j in range(n):
            total += (a[b, j] - a_tilde[b, j]) ** 2
    return math.sqrt(total / (batch * n))


def reference_dqn(q, q_tilde):
    """The fraction of rows whose best action differs, row by row."""
    def best(row):
        return max(range(len(row)), key=lambda a: row[a])
    return sum(best(q[b]) != best(q_tilde[b]) for b in range(len(q))) / len(q)


def check(ddpg=ddpg_distance, dqn=dqn_distance) -> bool:
    def compare():
        rng = np.random.default_rng(10)
        for batch, n in ((7, 3), (1, 4), (32, 2)):   # B ≠ N: the mean must span both axes
            a = np.tanh(rng.standard_normal((batch, n)))
            # the perturbation moves some action dimensions more than others
            a_tilde = np.clip(a + rng.standard_normal((batch, n)) * rng.uniform(0.05, 0.6, n), -1, 1)
            d = ddpg(a, a_tilde)
            assert isinstance(d, float), f"ddpg_distance must return a float, got {type(d)}"
            assert_close(d, reference_ddpg(a, a_tilde), f"DDPG distance (B = {batch}, N = {n})")
        for batch, k in ((10, 4), (25, 3), (6, 18)):
            q = rng.standard_normal((batch, k))
            q_tilde = q + rng.standard_normal((batch, k)) * 0.6   # some greedy actions change
            d = dqn(q, q_tilde)
            assert isinstance(d, float), f"dqn_distance must return a float, got {type(d)}"
            assert_close(d, reference_dqn(q, q_tilde), f"DQN distance (B = {batch}, {k} actions)")
    return run_check("action-space distances", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
