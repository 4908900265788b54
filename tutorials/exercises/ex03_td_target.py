"""Exercise 3 — the DQN training target, terminal vs truncated.

Task: return y = r + (1 − T) γ Q⁻(s̄', argmax_a π⁻(s̄')) ([dB20] sec. 4.2):
the target network's Q value at the action its *policy head* prefers.
rewards (B,), terminated (B,) of 0/1 floats, q_next_target and
logits_next_target (B, n_actions). A time-limit truncation is stored as
terminated = 0: it must still bootstrap.

Run ``python ex03_td_target.py`` to check against the target computed sample by
sample in ``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np

from checking import assert_close, run_check


def td_target(rewards, terminated, gamma, q_next_target, logits_next_target):
    # ---- your code here ----
    raise NotImplementedError


def reference(r, terminated, gamma, q_next, logits_next):
    """The target sample by sample, as the task states it."""
    y = np.empty(len(r))
    for i in range(len(r)):
        chosen = max(range(q_next.shape[1]), key=lambda a: logits_next[i, a])  # argmax π⁻
        y[i] = r[i] + (1 - terminated[i]) * gamma * q_next[i, chosen]
    return y


def check_batches():
    """The batches the check uses. Each holds a terminal sample (row 0) and a non-terminal
    one whose policy-head action is not the argmax of Q⁻ (row 1), so that every batch
    catches both classic mistakes: max Q⁻ instead of Q⁻ at argmax π⁻, and bootstrapping
    from a terminal state."""
    rng = np.random.default_rng(2)
    batches = []
    for batch, n_act in ((6, 3), (2, 2), (20, 7)):
        r, q_next = rng.standard_normal(batch), rng.standard_normal((batch, n_act))
        logits_next = rng.standard_normal((batch, n_act))
        terminated = (rng.random(batch) < 0.4).astype(float)
        terminated[:2] = 1.0, 0.0
        logits_next[1, np.argmin(q_next[1])] = logits_next[1].max() + 1.0  # π⁻ ≠ argmax Q⁻
        batches.append((r, terminated, 0.97, q_next, logits_next))
    return batches


def check(fn=td_target) -> bool:
    def compare():
        for args in check_batches():
            assert_close(fn(*args), reference(*args), "y")
    return run_check("TD target", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
