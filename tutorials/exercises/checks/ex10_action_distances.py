"""The check of ex10: both distances computed element by element, on copies of the inputs
taken before the call (a distance must not change its inputs)."""

import math

import numpy as np

from checking import assert_close

NAME = "action-space distances"
FUNCTIONS = ("ddpg_distance", "dqn_distance")
SEED = 10
CASES = (((7, 3), (1, 4), (32, 2)),             # DDPG: (B, N), B ≠ N: the mean spans both axes
         ((10, 4, 0), (25, 3, 0), (6, 18, 0),   # DQN: (B, n_actions, levels); levels 0: real
          (16, 3, 2)))                          # logits; else integers 0..levels−1 (ties)


def reference_ddpg(a, a_tilde):
    """The root of the mean squared difference, one element at a time."""
    batch, n = a.shape
    total = 0.0
    for b in range(batch):
        for j in range(n):
            total += (a[b, j] - a_tilde[b, j]) ** 2
    return math.sqrt(total / (batch * n))


def reference_dqn(q, q_tilde):
    """The fraction of rows whose best action differs, row by row (the best action: the
    first of equal maxima, as np.argmax takes it)."""
    def best(row):
        return max(range(len(row)), key=lambda a: row[a])
    return sum(best(q[b]) != best(q_tilde[b]) for b in range(len(q))) / len(q)


def called(distance, label, first, second, names):
    """``distance(first, second)`` (the function named ``label``), asserting that it left both inputs as they were."""
    kept = first.copy(), second.copy()
    d = distance(first, second)
    for name, given, before in zip(names, (first, second), kept):
        assert np.array_equal(given, before), \
            f"{label} changed its input {name} in place: compute on a copy"
    assert isinstance(d, float), f"{label} must return a float, got {type(d)}"
    return d


def logits(rng, batch, k, levels):
    """Q values (B, k) and a perturbed copy; with ``levels`` > 0 both are small integers,
    so rows hold equal maxima (a zero-initialised or saturated head)."""
    if levels:
        return (rng.integers(0, levels, (batch, k)).astype(float),
                rng.integers(0, levels, (batch, k)).astype(float))
    q = rng.standard_normal((batch, k))
    return q, q + rng.standard_normal((batch, k)) * 0.6          # some greedy actions change


def compare(ddpg_distance, dqn_distance, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    ddpg_cases, dqn_cases = cases
    for batch, n in ddpg_cases:
        a = np.tanh(rng.standard_normal((batch, n)))
        # the perturbation moves some action dimensions more than others
        a_tilde = np.clip(a + rng.standard_normal((batch, n)) * rng.uniform(0.05, 0.6, n), -1, 1)
        expected = reference_ddpg(a, a_tilde)
        d = called(ddpg_distance, "ddpg_distance", a, a_tilde, ("actions", "perturbed_actions"))
        assert_close(d, expected, f"DDPG distance (B = {batch}, N = {n})")
    for batch, k, levels in dqn_cases:
        q, q_tilde = logits(rng, batch, k, levels)
        expected = reference_dqn(q, q_tilde)
        d = called(dqn_distance, "dqn_distance", q, q_tilde, ("logits", "perturbed_logits"))
        ties = ", ties: the first of equal maxima is the greedy action" if levels else ""
        assert_close(d, expected, f"DQN distance (B = {batch}, {k} actions{ties})")
