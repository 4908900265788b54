"""Exercise 18 — the switch from DRL to CMA-ES, on a tiny problem.

At the switch ([dB20] sec. 4.4): restore θ* — ALL the network's parameters
(encoder θ_s and perturbed head θ̃_a) of the DRL episode with the highest
undiscounted return (a tie keeps the earlier episode; a return may be any
finite float, down to the lowest, −sys.float_info.max) —, freeze the
encoder, and start CMA-ES's search distribution N(μ, σ² C) at ([dB20] eq. 1,
which writes σ C for the same distribution: σ here is a standard deviation)

    μ₀ = θ_a*  as one flat vector (head arrays in key order, row by row,
               also an array held column by column in memory)
    C₀ = I     (n × n, n = the number of head parameters)
    σ₀ = calibrate(θ_s*, θ_a*): the eq. 2 loop run on θ*'s own policy        [dB20 eq. 2]

Task: ``switch(episodes, calibrate)`` where ``episodes`` is a list of dicts
{"return": G, "encoder": θ_s of that episode (dict), "head": θ̃_a played
(dict)} and ``calibrate(encoder, head) -> σ₀`` is given (call it once).
Return a dict {"encoder", "head", "mean", "sigma", "C"}: the encoder and
head of θ* as **copies** (each array's values and dtype as they are, each
dict in θ*'s key order), a new C at every switch (CMA-ES updates C in place:
a second switch must still start at I), and a mean that shares no memory
with them (CMA-ES moves its mean in place; the restored θ* must not move
with it), also when the head holds one array (a head without a bias: its
reshape is a view; the head's arrays are W0 (d, K) and b0 (K,), or W0
alone: no 0-d ones). Leave ``episodes`` as it was: the list in its order,
each episode's dicts and arrays (the run's log is not the switch's to
change).

Run ``python ex18_the_switch.py`` to check against the switch written out in
``checks/ex18_the_switch.py`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np


def switch(episodes, calibrate):
    # ---- your code here: return {"encoder", "head", "mean", "sigma", "C"} ----
    raise NotImplementedError


if __name__ == "__main__":
    from checking import self_check   # the check: checks/ex18_the_switch.py

    sys.exit(self_check("ex18_the_switch", switch))
