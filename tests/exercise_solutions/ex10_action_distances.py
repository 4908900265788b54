"""ex10: d_DDPG (RMS over batch and action dims) and d_DQN (fraction of changed argmax)."""

import numpy as np


def ddpg_distance(actions, perturbed_actions):
    diff = actions - perturbed_actions                              # (B, N)
    return float(np.sqrt(np.mean(diff * diff)))


def dqn_distance(logits, perturbed_logits):
    return float(np.mean(logits.argmax(axis=1) != perturbed_logits.argmax(axis=1)))


SOLUTION = (ddpg_distance, dqn_distance)

WRONG = {
    "DDPG: 1/N forgotten (mean over the batch of the squared norm)":
        (lambda a, b: float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1)))), dqn_distance),
    "DDPG: mean of per-dimension RMS (the root before the mean over dims)":
        (lambda a, b: float(np.mean(np.sqrt(np.mean((a - b) ** 2, axis=0)))), dqn_distance),
    "DDPG: the root forgotten": (lambda a, b: float(np.mean((a - b) ** 2)), dqn_distance),
    "DDPG: mean absolute difference": (lambda a, b: float(np.mean(np.abs(a - b))), dqn_distance),
    "DQN: argmax over the batch axis":
        (ddpg_distance, lambda q, p: float(np.mean(q.argmax(axis=0) != p.argmax(axis=0)))),
    "DQN: the fraction that agrees": (ddpg_distance, lambda q, p: 1.0 - dqn_distance(q, p)),
    "DQN: a count, not a fraction":
        (ddpg_distance, lambda q, p: float(np.sum(q.argmax(axis=1) != p.argmax(axis=1)))),
}
