"""ex03: y = r + (1 − T) γ Q⁻(s̄', argmax π⁻(s̄'))."""

import numpy as np


def td_target(rewards, terminated, gamma, q_next_target, logits_next_target):
    chosen = logits_next_target.argmax(axis=1)                     # argmax π⁻, (B,)
    q_chosen = q_next_target[np.arange(len(rewards)), chosen]      # Q⁻ at it, (B,)
    return rewards + (1 - terminated) * gamma * q_chosen


def _rows(q, logits):
    return q[np.arange(len(q)), logits.argmax(axis=1)]


def _rows_at(q, chosen):
    return q[np.arange(len(q)), chosen]


def _where_terminal(rewards, terminated, gamma, q_next_target, logits_next_target):
    chosen = logits_next_target.argmax(axis=-1)[:, None]
    q_chosen = np.take_along_axis(q_next_target, chosen, axis=-1)[:, 0]
    return np.where(terminated == 1, rewards, rewards + gamma * q_chosen)


def _one_hot(rewards, terminated, gamma, q_next_target, logits_next_target):
    picks = np.eye(q_next_target.shape[1])[logits_next_target.argmax(axis=1)]   # (B, n_actions)
    return rewards + gamma * (1 - terminated) * np.einsum("ba,ba->b", picks, q_next_target)


def _sample_by_sample(rewards, terminated, gamma, q_next_target, logits_next_target):
    y = np.array(rewards, dtype=float)
    for i, (q, logits) in enumerate(zip(q_next_target, logits_next_target)):
        if not terminated[i]:
            y[i] += gamma * q[int(np.argmax(logits))]
    return y


def _q_masked_in_place(rewards, terminated, gamma, q_next_target, logits_next_target):
    q_next_target *= (1 - terminated)[:, None]                      # the caller's Q⁻ rows zeroed
    return rewards + gamma * _rows(q_next_target, logits_next_target)


def _rewards_in_place(rewards, terminated, gamma, q_next_target, logits_next_target):
    rewards += (1 - terminated) * gamma * _rows(q_next_target, logits_next_target)
    return rewards                                                  # the caller's array


def _max_mask(rewards, terminated, gamma, q_next_target, logits_next_target):
    best = logits_next_target == logits_next_target.max(axis=1, keepdims=True)
    return rewards + (1 - terminated) * gamma * q_next_target[best]   # a tied row: 2+ entries


def _argmax_in_float32(rewards, terminated, gamma, q_next_target, logits_next_target):
    chosen = logits_next_target.astype(np.float32).argmax(axis=1)   # 1e-9 apart: a tie
    return rewards + (1 - terminated) * gamma * q_next_target[np.arange(len(rewards)), chosen]


def _argmax_of_unshifted_softmax(rewards, terminated, gamma, q_next_target, logits_next_target):
    e = np.exp(logits_next_target)                                  # inf beyond ~709
    chosen = (e / e.sum(axis=1, keepdims=True)).argmax(axis=1)      # a row of nan: action 0
    return rewards + (1 - terminated) * gamma * q_next_target[np.arange(len(rewards)), chosen]


def _argmax_of_shifted_softmax(rewards, terminated, gamma, q_next_target, logits_next_target):
    e = np.exp(logits_next_target - logits_next_target.max(axis=1, keepdims=True))
    chosen = (e / e.sum(axis=1, keepdims=True)).argmax(axis=1)      # [0, 1e-17]: exp ties
    return rewards + (1 - terminated) * gamma * q_next_target[np.arange(len(rewards)), chosen]


def _softmax_expectation(rewards, terminated, gamma, q_next_target, logits_next_target):
    p = np.exp(logits_next_target - logits_next_target.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    return rewards + (1 - terminated) * gamma * (p * q_next_target).sum(axis=1)


def _ties_within_1e_18(rewards, terminated, gamma, q_next_target, logits_next_target):
    top = logits_next_target.max(axis=1, keepdims=True)
    chosen = np.argmax(logits_next_target >= top - 1e-18, axis=1)  # "equal" within 1e-18
    return rewards + (1 - terminated) * gamma * _rows_at(q_next_target, chosen)


def _float32_from_200_actions(rewards, terminated, gamma, q_next_target, logits_next_target):
    if logits_next_target.shape[1] >= 200:                           # "to save memory"
        logits_next_target = logits_next_target.astype(np.float32)
    return td_target(rewards, terminated, gamma, q_next_target, logits_next_target)


def _tied_within_1e_320(rewards, terminated, gamma, q_next_target, logits_next_target):
    """argmax π⁻ as the first logit within 1e-320 of its row's maximum."""
    near = logits_next_target >= logits_next_target.max(axis=1, keepdims=True) - 1e-320
    best = near.argmax(axis=1)
    chosen = q_next_target[np.arange(len(best)), best]
    return rewards + (1.0 - terminated) * gamma * chosen


SOLUTION = (td_target,)

RIGHT = {
    "np.where on the terminal flag, Q⁻ by take_along_axis": (_where_terminal,),
    "a one-hot of argmax π⁻ and einsum": (_one_hot,),
    "sample by sample, bootstrapping the non-terminal ones": (_sample_by_sample,),
}

WRONG = {
    "r + γQ − T γQ (the terminal target r only up to rounding)":
        (lambda r, t, g, q, logits: r + g * _rows(q, logits) - t * g * _rows(q, logits),),
    "Q⁻ at argmax π⁻ by np.choose (64 actions at most)":
        (lambda r, t, g, q, logits: r + (1 - t) * g * np.choose(logits.argmax(axis=1), q.T),),
    "argmax π⁻ as the first of np.argsort(−logits) (its default sort is not stable)":
        (lambda r, t, g, q, logits: r + (1 - t) * g * _rows_at(
            q, np.argsort(-logits, axis=1)[:, 0]),),
    "γ hard-coded at 0.97": (lambda r, t, g, q, logits: td_target(r, t, 0.97, q, logits),),
    "argmax π⁻ of the logits / 1.5 (a temperature)":
        (lambda r, t, g, q, logits: td_target(r, t, g, q, logits / 1.5),),
    "argmax π⁻ of the logits divided by each row's L2 norm":
        (lambda r, t, g, q, logits: td_target(
            r, t, g, q, logits / np.maximum(np.linalg.norm(logits, axis=1, keepdims=True), 1e-300)),),
    "argmax π⁻ of the logits less their row's mean":
        (lambda r, t, g, q, logits: td_target(r, t, g, q, logits - logits.mean(axis=1, keepdims=True)),),
    "argmax π⁻ of the logits divided by the row's largest |logit|":
        (lambda r, t, g, q, logits: td_target(
            r, t, g, q, logits / np.maximum(np.abs(logits).max(axis=1, keepdims=True), 1e-300)),),
    "max Q⁻ instead of Q⁻ at argmax π⁻":
        (lambda r, t, g, q, logits: r + (1 - t) * g * q.max(axis=1),),
    "bootstraps from terminal states": (lambda r, t, g, q, logits: r + g * _rows(q, logits),),
    "(1 − T) multiplies the reward too": (lambda r, t, g, q, logits: (1 - t) * (r + g * _rows(q, logits)),),
    "T instead of (1 − T)": (lambda r, t, g, q, logits: r + t * g * _rows(q, logits),),
    "γ forgotten": (lambda r, t, g, q, logits: r + (1 - t) * _rows(q, logits),),
    "the terminal rows of the caller's q_next_target zeroed in place": (_q_masked_in_place,),
    "y accumulated into the caller's rewards": (_rewards_in_place,),
    "the mean of Q⁻ under softmax π⁻, not Q⁻ at argmax π⁻": (_softmax_expectation,),
    "Q⁻ picked by the mask logits == the row's max (a tied row gives every tied action)":
        (_max_mask,),
    "argmax π⁻ of the logits cast to float32 (near-ties go to the first)": (_argmax_in_float32,),
    "argmax π⁻ of the softmax exp(l)/Σ exp(l), not shifted by the row's max (nan beyond ~709)":
        (_argmax_of_unshifted_softmax,),
    "argmax π⁻ of the softmax shifted by the row's max (logits 1e-17 apart near 0 tie)":
        (_argmax_of_shifted_softmax,),
    "(1 − γ T) instead of (1 − T) γ":
        (lambda r, t, g, q, logits: r + (1 - g * t) * _rows(q, logits),),
    "argmax π⁻ the first logit within 1e-18 of the row's max (a tolerance on ties)":
        (_ties_within_1e_18,),
    "argmax π⁻ in float32 from 200 actions on": (_float32_from_200_actions,),
    "y clipped to ±1e6":
        (lambda r, t, g, q, logits: np.clip(td_target(r, t, g, q, logits), -1e6, 1e6),),
    "y squeezed (B = 1: 0-d)":
        (lambda r, t, g, q, logits: np.squeeze(td_target(r, t, g, q, logits)),),
    "y clipped to ±1e305":
        (lambda r, t, g, q, logits: np.clip(td_target(r, t, g, q, logits), -1e305, 1e305),),
    "subnormal y flushed to 0":
        (lambda r, t, g, q, logits: (lambda y: np.where(np.abs(y) < 2.2250738585072014e-308, 0.0, y))(td_target(r, t, g, q, logits)),),
    'equal maxima within 1e-320 (a tolerance on ties)':
        (_tied_within_1e_320,),
    'the logits clipped to ±1e10 first':
        (lambda r, t, g, q, logits: td_target(r, t, g, q, np.clip(logits, -1e10, 1e10)),),
    'y clipped to ±1e306':
        (lambda *args: np.clip(td_target(*args), -1e306, 1e306),),
}
