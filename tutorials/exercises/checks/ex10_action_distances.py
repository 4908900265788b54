"""The check of ex10: both distances computed element by element."""

import math

import numpy as np

from checking import assert_close

NAME = "action-space distances"
FUNCTIONS = ("ddpg_distance", "dqn_distance")
SEED = 10
CASES = (((7, 3), (1, 4), (32, 2)),             # DDPG: (B, N), B ≠ N: the mean spans both axes
         ((10, 4), (25, 3), (6, 18)))           # DQN: (B, n_actions)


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


def compare(ddpg_distance, dqn_distance, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    ddpg_cases, dqn_cases = cases
    for batch, n in ddpg_cases:
        a = np.tanh(rng.standard_normal((batch, n)))
        # the perturbation moves some action dimensions more than others
        a_tilde = np.clip(a + rng.standard_normal((batch, n)) * rng.uniform(0.05, 0.6, n), -1, 1)
        d = ddpg_distance(a, a_tilde)
        assert isinstance(d, float), f"ddpg_distance must return a float, got {type(d)}"
        assert_close(d, reference_ddpg(a, a_tilde), f"DDPG distance (B = {batch}, N = {n})")
    for batch, k in dqn_cases:
        q = rng.standard_normal((batch, k))
        q_tilde = q + rng.standard_normal((batch, k)) * 0.6   # some greedy actions change
        d = dqn_distance(q, q_tilde)
        assert isinstance(d, float), f"dqn_distance must return a float, got {type(d)}"
        assert_close(d, reference_dqn(q, q_tilde), f"DQN distance (B = {batch}, {k} actions)")
