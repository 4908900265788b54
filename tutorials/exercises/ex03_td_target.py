"""Exercise 3 — the DQN training target, terminal vs truncated.

Task: return y = r + (1 − T) γ Q⁻(s̄', argmax_a π⁻(s̄')) ([dB20] sec. 4.2):
the target network's Q value at the action its *policy head* prefers (of
equal maxima, the first, as np.argmax takes it: a zero-initialised head ties
every action, and a sort that is not stable need not put it first), the
logits compared in their float64 (float32 would tie logits 1e-9 apart) and
as they are: a logit may be any float64, in the hundreds or near 1e300
too, where exp (or a norm of them) overflows, and two may be 1e-17 apart near 0, where exp (shifted by the
row's max or not) gives 1.0 for both and ties them; equal means equal (no
tolerance: two may be one float spacing apart at 5e-324), at any number of
actions; y as it comes (r and Q⁻ may be 0.85e308, y 1.7e308, or 1e-310: no
clipping, no flushing). rewards (B,), terminated (B,) of 0/1 floats,
q_next_target and logits_next_target (B, n_actions). A time-limit truncation
is stored as terminated = 0: it must still bootstrap.

Run ``python ex03_td_target.py`` to check against the target computed sample by
sample in ``checks/ex03_td_target.py`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def td_target(rewards, terminated, gamma, q_next_target, logits_next_target):
    # ---- your code here ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex03_td_target.py

    sys.exit(self_check("ex03_td_target", td_target))
