"""Exercise 10 — the two action-space distances d(π, π̃) of [dB20] sec. 4.3.

Task: the eq. 2 rule compares a distance between the policy π and its
perturbed copy π̃ with a threshold δ. Write both distances, measured on a
batch of B observations (every one of them, however large B is):

    DDPG:  d = sqrt( (1/N) Σ_{j=1..N} mean_b (π(o_b)_j − π̃(o_b)_j)² )     [dB20 sec. 4.3]
           — the root of the mean over the batch AND the N action dimensions;
           ``actions`` and ``perturbed_actions`` are (B, N).
    DQN:   d = (1/B) Σ_b [argmax_a π(o_b)_a ≠ argmax_a π̃(o_b)_a]          [dB20 sec. 4.3]
           — the fraction of observations whose greedy action changes
           (of equal maxima, the first, as np.argmax takes it; a sort that
           is not stable need not put it first); ``logits`` and
           ``perturbed_logits`` are (B, n_actions).

Both return a Python float, computed in the inputs' float64: the check
gives perturbations as small as 1e-9 (square the differences, not
mean(a²) + mean(ã²) − 2 mean(a ã), which cancels), logits 1e-9 apart
(float32 would tie them), logits in the thousands (exp of them
overflows) and logits 1e-17 apart near 0 (exp of them, shifted by the row's
max or not, is 1.0 for both and ties them): compare the logits themselves,
equal meaning equal (no tolerance: two may be one float spacing apart at
1e-322), at any number of actions. The actions as given (not clipped: a
head without tanh gives actions beyond [−1, 1]), d as it comes (no small
distance flushed to 0: actions may be 1e-153 apart, or 1e150; below about
1e-154 the squares of the differences underflow, above about 1e154 they
overflow, in the formula itself).
(δ is then σ_a = 0.2 for DDPG, the ε-greedy fraction ε = 0.1 for DQN.)

Run ``python ex10_action_distances.py`` to check against both distances
computed element by element in ``checks/ex10_action_distances.py`` (exit code 0
on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def ddpg_distance(actions, perturbed_actions):
    # ---- your code here ----
    raise NotImplementedError


def dqn_distance(logits, perturbed_logits):
    # ---- your code here ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex10_action_distances.py

    sys.exit(self_check("ex10_action_distances", ddpg_distance, dqn_distance))
