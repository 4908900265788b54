"""The check of ex16: the loss against the sum written out (a log-softmax shifted by each row's
maximum, finite for any offset), the gradients against central finite differences of it."""

import math

import numpy as np

from checking import assert_close, assert_close_fd, numeric_gradient

NAME = "distilled head gradient"
FUNCTIONS = ("distill_loss_and_grad",)
SEED = 16
# (B, d, K, τ, Q scale, offset): Q = N(0, 1)·scale + scale, plus offset·(b + 1) on row b and
# offset on the student's b: with offset 1000 exp overflows unless each row's maximum is
# subtracted first
CASES = ((6, 4, 3, 0.5, 1.0, 0.0), (1, 3, 5, 2.0, 3.0, 0.0), (9, 2, 4, 40.0, 100.0, 0.0),
         (5, 3, 4, 1.0, 3.0, 1000.0))


def log_softmax_row(values):
    """log softmax of one row, written out: shifted by its maximum, so finite for any row."""
    shifted = [v - max(values) for v in values]
    log_total = math.log(sum(math.exp(v) for v in shifted))
    return [v - log_total for v in shifted]


def reference_loss(features, q_teacher, tau, W, b):
    """The mean KL divergence, row by row and action by action."""
    total = 0.0
    for s_bar, q in zip(features, q_teacher):
        teacher = log_softmax_row([v / tau for v in q])
        student = log_softmax_row(list(s_bar @ W + b))
        total += sum(math.exp(lp) * (lp - lp_s) for lp, lp_s in zip(teacher, student))
    return total / len(features)


def compare(distill_loss_and_grad, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for batch, d, k, tau, q_scale, offset in cases:
        features = rng.standard_normal((batch, d))
        q_teacher = rng.standard_normal((batch, k)) * q_scale + q_scale \
            + offset * np.arange(1, batch + 1)[:, None]
        W, b = rng.standard_normal((d, k)), rng.standard_normal(k) + offset
        loss = lambda: reference_loss(features, q_teacher, tau, W, b)  # noqa: E731
        mine, dW, db = distill_loss_and_grad(features, q_teacher, tau, W, b)
        what = f"(B = {batch}, K = {k}, τ = {tau}{f', logits offset by {offset:g}' if offset else ''})"
        assert_close(mine, loss(), f"loss {what}")
        assert_close_fd(dW, numeric_gradient(loss, W), f"dW {what}")
        assert_close_fd(db, numeric_gradient(loss, b), f"db {what}")
