"""The check of ex10: both distances computed element by element, on copies of the inputs
taken before the call (a distance must not change its inputs); perturbations of 1e-6 and 1e-9
(where an expanded square cancels), a few equal maxima among 100 actions (whose first a sort
that is not stable need not put first), logits 1e-9 apart (which float32 ties), logits in the
thousands (where exp overflows), logits 1e-17 apart near 0 (where exp ties them) and logits
one float spacing apart at leaders from 0.2 to 3 beside logits of −13 (which any rescaling, or
subtracting the mean, ties in some rows); and both on a batch of 3000 (every row counts)."""

import math

import numpy as np

from checking import assert_allclose, assert_close, call_again_changed

NAME = "action-space distances"
FUNCTIONS = ("ddpg_distance", "dqn_distance")
SEED = 10
CASES = (((7, 3), (1, 4), (32, 2),              # DDPG: (B, N[, perturbation[, scale]]), B ≠
          (32, 2, 1e-6), (16, 3, 1e-9),          # N: the mean spans both axes; tiny
          (12, 3, None, 3.0), (12, 3, None, 1e-150),    # perturbations; actions × scale,
          (12, 3, None, 1e150), (12, 3, None, 1e-153)),  # to where the squares stay finite
         ((10, 4, 0), (25, 3, 0), (6, 18, 0),   # DQN: (B, n_actions, levels[, scale]); levels
          (16, 3, 2), (12, 4, -1), (20, 3, 0, 1000.0),   # 0: real logits; −1: near ties;
          (14, 3, -2), (30, 4, -3), (6, 200, 2),   # −2: near ties at 0, 1e-17 apart; −3:
          (40, 100, -4), (10, 300, -1), (12, 4, -5)))   # one spacing apart at 0.9; −4: a few
#                                                 equal maxima kept or lowered; −5: one
#                                                 spacing apart at 1e-322; else integers
#                                                 0..levels−1 (ties); × scale
LARGE = (((3000, 2),), ((3000, 4, 0),))          # a batch of 3000, after the others: every row


def reference_ddpg(a, a_tilde):
    """The root of the mean squared difference, one element at a time."""
    batch, n = a.shape
    total = 0.0
    for b in range(batch):
        for j in range(n):
            total += (a[b, j] - a_tilde[b, j]) ** 2
    return math.sqrt(total / (batch * n))


def reference_dqn(q, q_tilde):
    """The fraction of rows whose best action differs, row by row (the best action: the
    first of equal maxima, as np.argmax takes it)."""
    def best(row):
        return max(range(len(row)), key=lambda a: row[a])
    return sum(best(q[b]) != best(q_tilde[b]) for b in range(len(q))) / len(q)


def called(distance, label, first, second, names):
    """``distance(first, second)`` (the function named ``label``), asserting that it left both
    inputs as they were; then called again on them, ``second`` filled with ``first`` in place
    (``call_again_changed``)."""
    kept = first.copy(), second.copy()
    d = distance(first, second)
    for name, given, before in zip(names, (first, second), kept):
        assert np.array_equal(given, before), \
            f"{label} changed its input {name} in place: compute on a copy"
    assert isinstance(d, float), f"{label} must return a float, got {type(d)}"
    call_again_changed(distance, (first, second), change=lambda args: np.copyto(*args[::-1]))
    return d


def logits(rng, batch, k, levels):
    """Q values (B, k) and a perturbed copy; with ``levels`` > 0 both are small integers,
    so rows hold equal maxima (a zero-initialised or saturated head); with −1, near ties;
    with −2, near ties at 0, 1e-17 apart; with −3, one float spacing apart; with −4, a few
    equal maxima, some of them lowered in the copy."""
    if levels == -5:
        return one_spacing_apart(rng, batch, k, tiny=True)
    if levels == -4:
        return later_maxima_lowered(rng, batch, k)
    if levels == -3:
        return one_spacing_apart(rng, batch, k)
    if levels == -2:
        return nearly_tied(rng, batch, k, gap=1e-17, at_zero=True)
    if levels < 0:
        return nearly_tied(rng, batch, k)
    if levels:
        return (rng.integers(0, levels, (batch, k)).astype(float),
                rng.integers(0, levels, (batch, k)).astype(float))
    q = rng.standard_normal((batch, k))
    return q, q + rng.standard_normal((batch, k)) * 0.6          # some greedy actions change


def nearly_tied(rng, batch, k, gap=1e-9, at_zero=False):
    """Q values whose actions 0 and 1 lead by about 1 and are ``gap`` apart, 1 the higher, and
    a copy where in some rows (row 0 among them) 0 is the higher: float64 tells the two
    apart in every row; at a gap of 1e-9 float32 (a spacing of ~2e-7 there) ties them, and
    takes 0 in all. ``at_zero``: action 0 at 0, so that at a gap of 1e-17 exp of the two
    (1.0 both, shifted by the row's max or not) ties them."""
    q = rng.standard_normal((batch, k))
    q[:, 0] = q.max(axis=1) + 1.0
    if at_zero:
        q -= q[:, :1]
    q[:, 1] = q[:, 0] + gap
    q_tilde, flipped = q.copy(), rng.random(batch) < 0.5
    flipped[0] = True
    q_tilde[flipped, 1] = q[flipped, 0] - gap
    return q, q_tilde


def one_spacing_apart(rng, batch, k, tiny=False):
    """Q values whose actions 0 and 1 are a leader and the next float above it (0.9 in row 0,
    from 0.2 to 3 in the others; ``tiny``: those × 1e-322, subnormal), the rest −13, and a copy where in
    some rows (row 0 among them) the two are swapped: the logits tell them apart; divided by
    the row's largest |logit|, by a temperature or a norm, or less the row's mean, some pairs
    round together, and at 1e-322 any tolerance on equal maxima ties them."""
    leaders = np.r_[0.9, 0.2 * 15 ** np.linspace(0, 1, batch - 1)] * (1e-322 if tiny else 1)
    q = np.full((batch, k), -13.0)
    q[:, 0], q[:, 1] = leaders, np.nextafter(leaders, np.inf)
    q_tilde, flipped = q.copy(), rng.random(batch) < 0.5
    flipped[0] = True
    q_tilde[flipped, :2] = q[flipped, 1::-1][:, :2]
    return q, q_tilde


def later_maxima_lowered(rng, batch, k):
    """Q values of integers 0–9 (a few equal maxima among many actions) and a copy where in
    half the rows each maximum after the first is lowered by 1 or not, at random (the greedy
    action stays), the other half drawn anew: a sort that is not stable need not put the
    first of equal maxima first, and which it puts first changes with the others."""
    q = rng.integers(0, 10, (batch, k)).astype(float)
    later = q == q.max(axis=1, keepdims=True)
    later[np.arange(batch), q.argmax(axis=1)] = False
    q_tilde = q - (later & (rng.random((batch, k)) < 0.5))
    anew = rng.random(batch) < 0.5
    q_tilde[anew] = rng.integers(0, 10, (anew.sum(), k))
    return q, q_tilde


def perturbed(rng, a, scale):
    """a moved by N(0, 1) noise, each dimension by its own scale in [0.05, 0.6] (some move
    more than others), or all by ``scale``; clipped to the action range [−1, 1]."""
    noise = rng.standard_normal(a.shape)
    return np.clip(a + noise * (rng.uniform(0.05, 0.6, a.shape[1]) if scale is None else scale),
                   -1, 1)


def compare(ddpg_distance, dqn_distance, seed=SEED, cases=CASES, large=LARGE):
    rng = np.random.default_rng(seed)
    for ddpg_cases, dqn_cases in (cases, large):
        compare_ddpg(ddpg_distance, rng, ddpg_cases)
        compare_dqn(dqn_distance, rng, dqn_cases)


def compare_ddpg(ddpg_distance, rng, ddpg_cases):
    """The DDPG distance on ``ddpg_cases`` (B, N[, perturbation[, scale]])."""
    for batch, n, *given in ddpg_cases:
        tiny, scale = given + [None, 1.0][len(given):]                # the defaults
        a = np.tanh(rng.standard_normal((batch, n)))
        a, a_tilde = a * scale, perturbed(rng, a, tiny) * scale
        expected = reference_ddpg(a, a_tilde)
        d = called(ddpg_distance, "ddpg_distance", a, a_tilde, ("actions", "perturbed_actions"))
        why = f", ã − a ~ {tiny:g}: square the differences; mean(a²) + mean(ã²) − " \
            "2 mean(a ã) loses them to cancellation" if tiny else ""
        if scale != 1.0:
            why += f", actions × {scale:g}: the actions as given (no clipping, no small " \
                "distances flushed to 0)"
        assert_allclose(d, expected, 1e-9, 0.0, f"DDPG distance (B = {batch}, N = {n}{why})")


def compare_dqn(dqn_distance, rng, dqn_cases):
    """The DQN distance on ``dqn_cases`` (B, n_actions, levels[, scale])."""
    for batch, k, levels, *scale in dqn_cases:
        q, q_tilde = (x * (scale[0] if scale else 1.0) for x in logits(rng, batch, k, levels))
        expected = reference_dqn(q, q_tilde)
        d = called(dqn_distance, "dqn_distance", q, q_tilde, ("logits", "perturbed_logits"))
        ties = {0: "", -1: ", actions 0 and 1 1e-9 apart, their order flipped in some rows: "
                           "float64 tells them apart, float32 ties them",
                -2: ", actions 0 and 1 near 0, their order flipped in some rows: logits 1e-17 "
                    "apart near 0: exp of them ties; compare the logits themselves",
                -3: ", actions 0 and 1 one float spacing apart (at 0.2–3), the rest −13, "
                    "their order flipped in some rows: divided by a temperature, a norm or the "
                    "largest |logit|, or less the mean, some pairs round together; compare the "
                    "logits themselves",
                -5: ", actions 0 and 1 one float spacing apart at 1e-322, their order flipped in "
                    "some rows: equal means equal, no tolerance",
                -4: ", integers 0–9, each row's later equal maxima lowered by 1 or not in the "
                    "copy of half the rows: the first of equal maxima is the greedy action (a "
                    "sort that is not stable need not put it first)"}.get(
            levels, ", ties: the first of equal maxima is the greedy action")
        if scale:
            ties += f", logits × {scale[0]:g}: exp of them overflows (beyond ~709); compare " \
                "the logits themselves"
        assert_close(d, expected, f"DQN distance (B = {batch}, {k} actions{ties})")
