"""The check of ex03: the DQN target computed sample by sample."""

import numpy as np

from checking import assert_close

NAME = "TD target"
FUNCTIONS = ("td_target",)
SEED = 2
CASES = ((6, 3), (2, 2), (20, 7))               # (batch, n_actions)


def reference(r, terminated, gamma, q_next, logits_next):
    """The target sample by sample, as the task states it."""
    y = np.empty(len(r))
    for i in range(len(r)):
        chosen = max(range(q_next.shape[1]), key=lambda a: logits_next[i, a])  # argmax π⁻
        y[i] = r[i] + (1 - terminated[i]) * gamma * q_next[i, chosen]
    return y


def check_batches(seed=SEED, cases=CASES):
    """The batches the check uses. Each holds a terminal sample (row 0) and a non-terminal
    one whose policy-head action is not the argmax of Q⁻ (row 1), so that every batch
    catches both classic mistakes: max Q⁻ instead of Q⁻ at argmax π⁻, and bootstrapping
    from a terminal state."""
    rng = np.random.default_rng(seed)
    batches = []
    for batch, n_act in cases:
        r, q_next = rng.standard_normal(batch), rng.standard_normal((batch, n_act))
        logits_next = rng.standard_normal((batch, n_act))
        terminated = (rng.random(batch) < 0.4).astype(float)
        terminated[:2] = 1.0, 0.0
        logits_next[1, np.argmin(q_next[1])] = logits_next[1].max() + 1.0  # π⁻ ≠ argmax Q⁻
        batches.append((r, terminated, 0.97, q_next, logits_next))
    return batches


def compare(td_target, seed=SEED, cases=CASES):
    for args in check_batches(seed, cases):
        assert_close(td_target(*args), reference(*args), "y")
