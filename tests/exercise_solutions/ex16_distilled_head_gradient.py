"""ex16: mean KL(softmax(Q/τ) ‖ softmax(s̄ W + b)) and its gradient."""

import numpy as np


def _log_softmax(z):
    shifted = z - z.max(axis=1, keepdims=True)
    return shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))


def _distill(features, q_teacher, tau, W, b, *, temperature=True, sign=1.0, per_batch=True,
             reverse=False):
    log_p = _log_softmax(q_teacher / tau if temperature else q_teacher)          # teacher
    log_q = _log_softmax(features @ W + b)                                       # student (B, K)
    p, q = np.exp(log_p), np.exp(log_q)
    batch = len(features)
    loss = float(np.sum(p * (log_p - log_q)) / batch)
    dz = sign * (q - p) / (batch if per_batch else 1)                            # ∂L/∂z (B, K)
    if reverse:   # the gradient of KL(q ‖ p) instead
        inner = log_q - log_p
        dz = q * (inner - np.sum(q * inner, axis=1, keepdims=True)) / batch
    return loss, features.T @ dz, dz.sum(axis=0)                                 # (d, B) @ (B, K)


def distill_loss_and_grad(features, q_teacher, tau, W, b):
    return _distill(features, q_teacher, tau, W, b)


def _variant(**how):
    return lambda *args: _distill(*args, **how)


SOLUTION = (distill_loss_and_grad,)

WRONG = {
    "τ forgotten (teacher softmax(Q))": (_variant(temperature=False),),
    "gradient sign flipped (p − q)": (_variant(sign=-1.0),),
    "1/B forgotten in the gradient": (_variant(per_batch=False),),
    "the gradient of the reverse KL(π' ‖ π)": (_variant(reverse=True),),
    "db averaged over the batch twice":
        (lambda *args: (lambda r: (r[0], r[1], r[2] / len(args[0])))(_distill(*args)),),
}
