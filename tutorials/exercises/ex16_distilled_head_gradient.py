"""Exercise 16 — the gradient of a distilled policy head.

For Atari the paper distils the DQN's head into a smaller one before
CMA-ES ([dB20] sec. 5, after Parisotto et al. 2015): a softmax student
π'(·|s̄) = softmax(s̄ W + b) learns to match the teacher's
π(·|s̄) = softmax(Q(s̄, ·)/τ) on replay features s̄, by minimising

    L = (1/B) Σ_b Σ_a π(a|s̄_b) (log π(a|s̄_b) − log π'(a|s̄_b))     (mean KL(π ‖ π'))

The teacher is a constant. (The paper's teacher is the original policy head's
softmax over its logits, τ = 1; Parisotto et al. distil from Q values with a
temperature τ, the general form used here.) Task: return ``(loss, dW, db)``
for features (B, d), teacher Q values q_teacher (B, K), temperature tau > 0
(any: 1e-300 too, on Q values as small; no floor), W (d, K), b (K,): dW (d,
K) and db (K,) are ∂L/∂W and ∂L/∂b. Hint: first find ∂L/∂z for the student's
logits z = s̄ W + b (softmax's Jacobian and the log cancel to something
short). Subtract each row's maximum before exponentiating: softmax does not
change, and exp cannot overflow. Take the logs as a log-softmax, z − max z −
log Σ exp(z − max z), not as np.log of a softmax: where a row's values lie
over ~745 apart (the check has such rows, in Q/τ and in the student's
logits), its smaller probabilities underflow to 0. The loss a number (not an
array of shape (1,)), the log-probabilities and gradients as they come (no
floor: a row's logits may lie 1e300 apart; no small values flushed to 0: a
probability may be e^−736, subnormal). Leave the inputs as they were
(q_teacher too: shift a copy, not the caller's array).

Run ``python ex16_distilled_head_gradient.py`` to check the loss against the
sum written out in ``checks/ex16_distilled_head_gradient.py`` and the gradients
against central finite differences of it (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def distill_loss_and_grad(features, q_teacher, tau, W, b):
    # ---- your code here: return loss, dW, db ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex16_distilled_head_gradient.py

    sys.exit(self_check("ex16_distilled_head_gradient", distill_loss_and_grad))
