"""ex16: mean KL(softmax(Q/τ) ‖ softmax(s̄ W + b)) and its gradient."""

import numpy as np


def _log_softmax(z):
    shifted = z - z.max(axis=1, keepdims=True)
    return shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))


def _naive_log_softmax(z):
    return z - np.log(np.exp(z).sum(axis=1, keepdims=True))


def _batch_max_log_softmax(z):
    shifted = z - z.max()                     # one shift for the batch: rows far below it → 0/0
    return shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))


def _column_max_log_softmax(z):
    shifted = z - z.max(axis=0, keepdims=True)
    return shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))


def _distill(features, q_teacher, tau, W, b, *, temperature=True, sign=1.0, per_batch=True,
             reverse=False, teacher=_log_softmax, student=_log_softmax, entropy=True,
             over_actions=False, student_tau=False):
    log_p = teacher(q_teacher / tau if temperature else q_teacher)               # teacher
    log_q = student((features @ W + b) / (tau if student_tau else 1.0))          # student (B, K)
    p, q = np.exp(log_p), np.exp(log_q)
    batch = len(features)
    kl = p * (log_p - log_q) if entropy else -p * log_q
    loss = float(np.sum(kl) / (batch * q_teacher.shape[1] if over_actions else batch))
    dz = sign * (q - p) / (batch if per_batch else 1)                            # ∂L/∂z (B, K)
    if reverse:   # the gradient of KL(q ‖ p) instead
        inner = log_q - log_p
        dz = q * (inner - np.sum(q * inner, axis=1, keepdims=True)) / batch
    return loss, features.T @ dz, dz.sum(axis=0)                                 # (d, B) @ (B, K)


def distill_loss_and_grad(features, q_teacher, tau, W, b):
    return _distill(features, q_teacher, tau, W, b)


def _variant(**how):
    return lambda *args: _distill(*args, **how)


def _log_of_softmax(z):
    """np.log of a softmax shifted by each row's maximum: log 0 = −inf where a probability
    underflows (a row's values over ~745 apart)."""
    e = np.exp(z - z.max(axis=1, keepdims=True))
    return np.log(e / e.sum(axis=1, keepdims=True))


def _row_loop(features, q_teacher, tau, W, b, batch_max=False):
    """Row by row, log-softmaxes in the log domain, each shifted by its row's maximum; with
    ``batch_max`` the student's logits by the batch's (a constant for each row too, but a row
    far below it underflows to 0/0)."""
    z = features @ W + b
    loss, dz = 0.0, np.zeros_like(z)
    for i, (q, z_row) in enumerate(zip(q_teacher, z)):
        t = q / tau - np.max(q / tau)
        log_p = t - np.log(np.exp(t).sum())
        top = z.max() if batch_max else z_row.max()
        log_p_s = (z_row - top) - np.log(np.exp(z_row - top).sum())
        p = np.exp(log_p)
        loss += float(np.sum(p * (log_p - log_p_s)))
        dz[i] = np.exp(log_p_s) - p
    dz /= len(features)
    return loss / len(features), np.einsum("bd,bk->dk", features, dz), np.einsum("bk->k", dz)


def _logaddexp_reduce(features, q_teacher, tau, W, b):
    """log Σ exp of each row by np.logaddexp.reduce (pairwise, stable); p − p' from them."""
    t, z = q_teacher / tau, features @ W + b
    log_p = t - np.logaddexp.reduce(t, axis=1, keepdims=True)
    log_p_s = z - np.logaddexp.reduce(z, axis=1, keepdims=True)
    p = np.exp(log_p)
    dz = (np.exp(log_p_s) - p) / len(features)
    return float(np.sum(p * (log_p - log_p_s)) / len(features)), features.T @ dz, dz.sum(axis=0)


def _softmax_then_log(features, q_teacher, tau, W, b):
    """Softmax shifted by each row's maximum, then np.log of it."""
    def softmax(x):
        e = np.exp(x - x.max(axis=1, keepdims=True))
        return e / e.sum(axis=1, keepdims=True)
    p, p_s = softmax(q_teacher / tau), softmax(features @ W + b)
    dz = (p_s - p) / len(features)
    loss = np.mean(np.sum(p * np.log(p / p_s), axis=1))
    return float(loss), features.T @ dz, dz.sum(axis=0)


def _teacher_shifted_in_place(features, q_teacher, tau, W, b):
    q_teacher -= q_teacher.max(axis=1, keepdims=True)               # the caller's Q values
    return distill_loss_and_grad(features, q_teacher, tau, W, b)


def _floored_log_softmax(z):
    return np.maximum(_log_softmax(z), -1e5)                        # "nothing near −inf"


def _small_dz_flushed(features, q_teacher, tau, W, b):
    p = np.exp(_log_softmax(q_teacher / tau))
    q = np.exp(_log_softmax(features @ W + b))
    dz = (q - p) / len(features)
    dz[np.abs(dz) < 1e-9] = 0.0                                     # "sparsify"
    loss = distill_loss_and_grad(features, q_teacher, tau, W, b)[0]
    return loss, features.T @ dz, dz.sum(axis=0)


def _floored_at_1e7(z):
    return np.maximum(_log_softmax(z), -1e7)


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


def _floored_at_1e10(z):
    return np.maximum(_log_softmax(z), -1e10)


SOLUTION = (distill_loss_and_grad,)

RIGHT = {
    "row loop in the log domain, each row shifted by its maximum, einsum": (_row_loop,),
    "each row's log Σ exp by np.logaddexp.reduce": (_logaddexp_reduce,),
}

WRONG = {
    "τ forgotten (teacher softmax(Q))": (_variant(temperature=False),),
    "gradient sign flipped (p − q)": (_variant(sign=-1.0),),
    "1/B forgotten in the gradient": (_variant(per_batch=False),),
    "the gradient of the reverse KL(π' ‖ π)": (_variant(reverse=True),),
    "db averaged over the batch twice":
        (lambda *args: (lambda r: (r[0], r[1], r[2] / len(args[0])))(_distill(*args)),),
    "softmaxes without the row maximum subtracted (exp overflows)":
        (_variant(teacher=_naive_log_softmax, student=_naive_log_softmax),),
    "the teacher shifted by the batch-wide maximum (its rows far below it: 0/0)":
        (_variant(teacher=_batch_max_log_softmax),),
    "the student's logits shifted by the batch-wide maximum (its rows far below it: 0/0)":
        (_variant(student=_batch_max_log_softmax),),
    "the maximum subtracted per column (axis 0)":
        (_variant(teacher=_column_max_log_softmax, student=_column_max_log_softmax),),
    "loss the cross-entropy (the teacher's entropy dropped)": (_variant(entropy=False),),
    "loss averaged over B·K": (_variant(over_actions=True),),
    "τ applied to the student's logits too": (_variant(student_tau=True),),
    "softmaxes shifted by each row's max, then log(p / p') (log 0 where a row spans > 745)":
        (_softmax_then_log,),
    "np.log of the teacher's softmax (its Q/τ over 745 apart: 0 · −inf)":
        (_variant(teacher=_log_of_softmax),),
    "np.log of the student's softmax (its logits over 745 apart: log 0)":
        (_variant(student=_log_of_softmax),),
    "the caller's q_teacher shifted by its rows' maxima in place": (_teacher_shifted_in_place,),
    "row loop in the log domain, the student's logits shifted by the batch-wide max (its rows "
    "far below it: 0/0)": (lambda *args: _row_loop(*args, batch_max=True),),
    "the loss an array of shape (1,)":
        (lambda *args: (lambda loss, dW, db: (np.array([loss]), dW, db))(
            *distill_loss_and_grad(*args)),),
    "the log-probabilities floored at −1e5":
        (_variant(teacher=_floored_log_softmax, student=_floored_log_softmax),),
    "∂L/∂z below 1e-9 flushed to 0": (_small_dz_flushed,),
    "the log-probabilities floored at −1e7":
        (_variant(teacher=_floored_at_1e7, student=_floored_at_1e7),),
    'the result kept by the identity of its inputs':
        (_kept_by_identity(distill_loss_and_grad),),
    'dW and db below 1e-290 flushed to 0':
        (lambda *args: (lambda loss, dW, db: (loss, np.where(abs(dW) < 1e-290, 0.0, dW), np.where(abs(db) < 1e-290, 0.0, db)))(*distill_loss_and_grad(*args)),),
    'the log-probabilities floored at −1e10':
        (_variant(teacher=_floored_at_1e10, student=_floored_at_1e10),),
    'τ floored at 1e-3':
        (lambda features, q, tau, W, b: distill_loss_and_grad(features, q, max(tau, 1e-3), W, b),),
}
