"""Exercise 16 — the gradient of a distilled policy head.

For Atari the paper distils the DQN's head into a smaller one before
CMA-ES ([dB20] sec. 5, after Parisotto et al. 2015): a softmax student
π'(·|s̄) = softmax(s̄ W + b) learns to match the teacher's
π(·|s̄) = softmax(Q(s̄, ·)/τ) on replay features s̄, by minimising

    L = (1/B) Σ_b Σ_a π(a|s̄_b) (log π(a|s̄_b) − log π'(a|s̄_b))     (mean KL(π ‖ π'))

The teacher is a constant. (The paper's teacher is the original policy head's
softmax over its logits, τ = 1; Parisotto et al. distil from Q values with a
temperature τ, the general form used here.) Task: return ``(loss, dW, db)`` for features
(B, d), teacher Q values q_teacher (B, K), temperature tau > 0, W (d, K),
b (K,): dW (d, K) and db (K,) are ∂L/∂W and ∂L/∂b. Hint: first find
∂L/∂z for the student's logits z = s̄ W + b (softmax's Jacobian and the
log cancel to something short). Subtract each row's maximum before
exponentiating: softmax does not change, and exp cannot overflow.

Run ``python ex16_distilled_head_gradient.py`` to check the loss against the
sum written out in ``check`` and the gradients against central finite
differences of it (exit code 0 on PASS, 1 on FAIL).
"""

import math
import sys

import numpy as np

from checking import assert_close, assert_close_fd, numeric_gradient, run_check


def distill_loss_and_grad(features, q_teacher, tau, W, b):
    # ---- your code here: return loss, dW, db ----
    raise NotImplementedError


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


def check(fn=distill_loss_and_grad) -> bool:
    def compare():
        rng = np.random.default_rng(16)
        for batch, d, k, tau, q_scale in ((6, 4, 3, 0.5, 1.0), (1, 3, 5, 2.0, 3.0),
                                          (9, 2, 4, 40.0, 100.0)):
            features = rng.standard_normal((batch, d))
            q_teacher = rng.standard_normal((batch, k)) * q_scale + q_scale
            W, b = rng.standard_normal((d, k)), rng.standard_normal(k)
            loss = lambda: reference_loss(features, q_teacher, tau, W, b)  # noqa: E731
            mine, dW, db = fn(features, q_teacher, tau, W, b)
            what = f"(B = {batch}, K = {k}, τ = {tau})"
            assert_close(mine, loss(), f"loss {what}")
            assert_close_fd(dW, numeric_gradient(loss, W), f"dW {what}")
            assert_close_fd(db, numeric_gradient(loss, b), f"db {what}")
    return run_check("distilled head gradient", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
