"""ex03: y = r + (1 − T) γ Q⁻(s̄', argmax π⁻(s̄'))."""

import numpy as np


def td_target(rewards, terminated, gamma, q_next_target, logits_next_target):
    chosen = logits_next_target.argmax(axis=1)                     # argmax π⁻, (B,)
    q_chosen = q_next_target[np.arange(len(rewards)), chosen]      # Q⁻ at it, (B,)
    return rewards + (1 - terminated) * gamma * q_chosen


def _rows(q, logits):
    return q[np.arange(len(q)), logits.argmax(axis=1)]


SOLUTION = (td_target,)

WRONG = {
    "max Q⁻ instead of Q⁻ at argmax π⁻":
        (lambda r, t, g, q, logits: r + (1 - t) * g * q.max(axis=1),),
    "bootstraps from terminal states": (lambda r, t, g, q, logits: r + g * _rows(q, logits),),
    "(1 − T) multiplies the reward too": (lambda r, t, g, q, logits: (1 - t) * (r + g * _rows(q, logits)),),
    "T instead of (1 − T)": (lambda r, t, g, q, logits: r + t * g * _rows(q, logits),),
    "γ forgotten": (lambda r, t, g, q, logits: r + (1 - t) * _rows(q, logits),),
}
