"""The check of ex16: the loss against the sum written out, the gradients against central
finite differences of it."""

import math

import numpy as np

from checking import assert_close, assert_close_fd, numeric_gradient

NAME = "distilled head gradient"
FUNCTIONS = ("distill_loss_and_grad",)
SEED = 16
CASES = ((6, 4, 3, 0.5, 1.0), (1, 3, 5, 2.0, 3.0), (9, 2, 4, 40.0, 100.0))  # (B, d, K, τ, Q scale)


def softmax_row(values):
    """softmax of one row, written out (shifted by its maximum)."""
    top = max(values)
    e = [math.exp(v - top) for v in values]
    return [x / sum(e) for x in e]


def reference_loss(features, q_teacher, tau, W, b):
    """The mean KL divergence, row by row and action by action."""
    total = 0.0
    for s_bar, q in zip(features, q_teacher):
        teacher = softmax_row([v / tau for v in q])
        student = softmax_row(list(s_bar @ W + b))
        total += sum(p * (math.log(p) - math.log(p_s)) for p, p_s in zip(teacher, student))
    return total / len(features)


def compare(distill_loss_and_grad, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for batch, d, k, tau, q_scale in cases:
        features = rng.standard_normal((batch, d))
        q_teacher = rng.standard_normal((batch, k)) * q_scale + q_scale
        W, b = rng.standard_normal((d, k)), rng.standard_normal(k)
        loss = lambda: reference_loss(features, q_teacher, tau, W, b)  # noqa: E731
        mine, dW, db = distill_loss_and_grad(features, q_teacher, tau, W, b)
        what = f"(B = {batch}, K = {k}, τ = {tau})"
        assert_close(mine, loss(), f"loss {what}")
        assert_close_fd(dW, numeric_gradient(loss, W), f"dW {what}")
        assert_close_fd(db, numeric_gradient(loss, b), f"db {what}")
