"""ex10: d_DDPG (RMS over batch and action dims) and d_DQN (fraction of changed argmax)."""

import numpy as np


def ddpg_distance(actions, perturbed_actions):
    diff = actions - perturbed_actions                              # (B, N)
    return float(np.sqrt(np.mean(diff * diff)))


def dqn_distance(logits, perturbed_logits):
    return float(np.mean(logits.argmax(axis=1) != perturbed_logits.argmax(axis=1)))


def _dqn_shifted_in_place(logits, perturbed_logits):
    """Each row's maximum subtracted in place "for stability": the caller's logits change."""
    logits -= logits.max(axis=1, keepdims=True)
    perturbed_logits -= perturbed_logits.max(axis=1, keepdims=True)
    return dqn_distance(logits, perturbed_logits)


def _ddpg_difference_in_place(actions, perturbed_actions):
    actions -= perturbed_actions                                    # the caller's actions change
    return float(np.sqrt(np.mean(actions ** 2)))


def _last_of_equal_maxima(logits, perturbed_logits):
    """The greedy action taken as the last index of the sorted row."""
    last = np.argsort(logits, axis=1, kind="stable")[:, -1]
    last_tilde = np.argsort(perturbed_logits, axis=1, kind="stable")[:, -1]
    return float(np.mean(last != last_tilde))


def _ddpg_expanded_square(actions, perturbed_actions):
    """mean((a − ã)²) expanded: for a tiny perturbation the three terms cancel."""
    mean_square = np.mean(actions ** 2) + np.mean(perturbed_actions ** 2) \
        - 2 * np.mean(actions * perturbed_actions)
    return float(np.sqrt(max(mean_square, 0.0)))


def _dqn_in_float32(logits, perturbed_logits):
    return dqn_distance(logits.astype(np.float32), perturbed_logits.astype(np.float32))


def _dqn_unshifted_softmax(logits, perturbed_logits):
    """The greedy action as the argmax of exp(q)/Σ exp(q): a row beyond ~709 is nan, action 0."""
    def greedy(q):
        e = np.exp(q)
        return (e / e.sum(axis=1, keepdims=True)).argmax(axis=1)
    return float(np.mean(greedy(logits) != greedy(perturbed_logits)))


def _ddpg_frobenius(actions, perturbed_actions):
    return float(np.linalg.norm(actions - perturbed_actions) / np.sqrt(actions.size))


def _dqn_count(logits, perturbed_logits):
    return np.count_nonzero(logits.argmax(axis=1) - perturbed_logits.argmax(axis=1)) / len(logits)


def _ddpg_einsum(actions, perturbed_actions):
    diff = actions - perturbed_actions
    per_dim = np.einsum("bj,bj->j", diff, diff) / len(diff)          # mean over the batch
    return float(np.sqrt(per_dim.sum() / diff.shape[1]))


def _dqn_row_loop(logits, perturbed_logits):
    changed = sum(int(np.argmax(row) != np.argmax(row_tilde))
                  for row, row_tilde in zip(logits, perturbed_logits))
    return changed / len(logits)


def _dqn_rows_of_shifted_softmax(logits, perturbed_logits):
    """The greedy action as the argmax of each row's softmax shifted by its max: no overflow,
    but logits 1e-17 apart near 0 both give exp 1.0 and tie (action 0)."""
    changed = 0
    for row, row_tilde in zip(logits, perturbed_logits):
        p = np.exp(row - row.max())
        p_tilde = np.exp(row_tilde - row_tilde.max())
        changed += int(np.argmax(p / p.sum()) != np.argmax(p_tilde / p_tilde.sum()))
    return changed / len(logits)


def _greedy_within_1e_18(q):
    return np.argmax(q >= q.max(axis=1, keepdims=True) - 1e-18, axis=1)   # "equal" within 1e-18


def _float32_above_150_actions(logits, perturbed_logits):
    if logits.shape[1] > 150:                                       # "to save memory"
        logits, perturbed_logits = logits.astype(np.float32), perturbed_logits.astype(np.float32)
    return dqn_distance(logits, perturbed_logits)


def _kept_by_identity(function):
    """``function``, its results kept by the identity of its arguments (held, so that no id is
    reused; numbers by value): stale once the caller changes an array in place and calls again."""
    kept = {}

    def answer(*args, **kwargs):
        key = (*(a if type(a) in (int, float) else id(a) for a in args),
               *sorted(kwargs.items()))
        if key not in kept:
            kept[key] = (args, function(*args, **kwargs))
        return kept[key][1]
    return answer


def _dqn_tied_within_1e_320(logits, perturbed_logits):
    first = [(q >= q.max(axis=1, keepdims=True) - 1e-320).argmax(axis=1)
             for q in (logits, perturbed_logits)]
    return float(np.mean(first[0] != first[1]))


SOLUTION = (ddpg_distance, dqn_distance)

RIGHT = {
    "DDPG: Frobenius norm over sqrt(B N); DQN: count_nonzero of the argmax difference":
        (_ddpg_frobenius, _dqn_count),
    "DDPG: einsum per dimension, then the mean over dims; DQN: row loop, argmax of each row":
        (_ddpg_einsum, _dqn_row_loop),
}

WRONG = {
    "DQN: the argmax of the logits / 1.5 (a temperature)":
        (ddpg_distance, lambda q, q_tilde: dqn_distance(q / 1.5, q_tilde / 1.5)),
    "DQN: the argmax of the logits divided by each row's largest |logit|":
        (ddpg_distance, lambda q, q_tilde: dqn_distance(*(
            x / np.maximum(np.abs(x).max(axis=1, keepdims=True), 1e-300) for x in (q, q_tilde)))),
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
    "DQN: each row's max subtracted in place (the caller's logits change)":
        (ddpg_distance, _dqn_shifted_in_place),
    "DDPG: the difference taken in place in actions": (_ddpg_difference_in_place, dqn_distance),
    "DQN: the last of equal maxima is the greedy action": (ddpg_distance, _last_of_equal_maxima),
    "DQN: the greedy action the first of np.argsort(−q) (its default sort is not stable)":
        (ddpg_distance, lambda q, p: float(np.mean(np.argsort(-q, axis=1)[:, 0]
                                                   != np.argsort(-p, axis=1)[:, 0]))),
    "DDPG: np.std of the difference (its mean subtracted)":
        (lambda a, b: float(np.std(a - b)), dqn_distance),
    "DDPG: the mean square expanded as mean(a²) + mean(ã²) − 2 mean(a ã) (cancellation)":
        (_ddpg_expanded_square, dqn_distance),
    "DQN: the argmax of float32 copies of the logits (near-ties go to the first)":
        (ddpg_distance, _dqn_in_float32),
    "DQN: the argmax of the softmax exp(q)/Σ exp(q), not shifted by the row's max (nan beyond "
    "~709)": (ddpg_distance, _dqn_unshifted_softmax),
    "DQN: row loop, argmax of the softmax shifted by the row's max (logits 1e-17 apart near 0 "
    "tie)": (ddpg_distance, _dqn_rows_of_shifted_softmax),
    "DDPG: the actions clipped to [−1, 1] first":
        (lambda a, p: ddpg_distance(np.clip(a, -1, 1), np.clip(p, -1, 1)), dqn_distance),
    "DDPG: a distance below 1e-12 returned as 0":
        (lambda a, p: (lambda d: 0.0 if d < 1e-12 else d)(ddpg_distance(a, p)), dqn_distance),
    "DQN: the greedy action the first within 1e-18 of the row's max (a tolerance on ties)":
        (ddpg_distance,
         lambda q, p: float(np.mean(_greedy_within_1e_18(q) != _greedy_within_1e_18(p)))),
    "DQN: float32 above 150 actions": (ddpg_distance, _float32_above_150_actions),
    'DQN: the distance kept by the identity of the logits':
        (ddpg_distance, _kept_by_identity(dqn_distance)),
    'DDPG: the actions clipped to [−5, 5]':
        (lambda a, b: ddpg_distance(np.clip(a, -5, 5), np.clip(b, -5, 5)), dqn_distance),
    'DDPG: a distance below 1e-152 flushed to 0':
        (lambda a, b: (lambda d: 0.0 if d < 1e-152 else d)(ddpg_distance(a, b)), dqn_distance),
    'DQN: equal maxima within 1e-320 (a tolerance on ties)':
        (ddpg_distance, _dqn_tied_within_1e_320),
    'both distances on the first 256 rows only':
        (lambda a, b: ddpg_distance(a[:256], b[:256]), lambda q, p: dqn_distance(q[:256], p[:256])),
    'both distances on the first 1024 rows only':
        (lambda a, b: ddpg_distance(a[:1024], b[:1024]), lambda q, p: dqn_distance(q[:1024], p[:1024])),
}
