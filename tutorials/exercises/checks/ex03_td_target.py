"""The check of ex03: the DQN target computed sample by sample, on rows of tied logits (argmax
π⁻ the first of equal maxima), of small integers over 100 actions (a few equal maxima, which a
sort that is not stable may reorder), of two logits 1e-9 apart (float64 tells them apart,
float32 ties them), of logits near 800–900 (where exp overflows), of two logits 1e-17 apart
near 0 (where exp ties them) and of two one float spacing apart at 0.9 beside logits of −13
(which dividing by the largest |logit| or subtracting the mean ties), and the inputs left as
they were (a replay batch is not the target's to change)."""

import numpy as np

from checking import assert_close, call_keeping_inputs

NAME = "TD target"
FUNCTIONS = ("td_target",)
SEED = 2
CASES = ((6, 3), (2, 2), (20, 7), (30, 4), (9, 200),   # (batch, n_actions): 200 ties in row 0
         (40, 100), (1, 3))                            # rows 8 on: integers 0–9; B = 1
GAMMAS = (0.97, 0.9, 0.99)                     # γ of batch i: GAMMAS[i % 3]


def reference(r, terminated, gamma, q_next, logits_next):
    """The target sample by sample, as the task states it."""
    y = np.empty(len(r))
    for i in range(len(r)):
        chosen = max(range(q_next.shape[1]), key=lambda a: logits_next[i, a])  # argmax π⁻
        y[i] = r[i] + (1 - terminated[i]) * gamma * q_next[i, chosen]
    return y


def check_batches(seed=SEED, cases=CASES):
    """The batches the check uses. Each holds a terminal sample (row 0) and a non-terminal
    one whose policy-head action is not the argmax of Q⁻ (row 1), so that every batch
    catches both classic mistakes: max Q⁻ instead of Q⁻ at argmax π⁻, and bootstrapping
    from a terminal state (row 1: π⁻ the last action, Q⁻'s argmax the first); in a batch of 9
    or more, row 1's logits are 1e300 and more (no clipping of them; a norm or a softmax of
    them overflows). Rows 0 and 2 (a non-terminal one, where the batch has it) hold
    tied logits, as a zero-initialised head gives: argmax π⁻ is the first of the maxima.
    Row 3 (non-terminal, where the batch has it) leads with actions 0 and 1, 1e-9 apart and 1
    the higher: float64 tells them apart, float32 (a spacing of ~2e-7 there) ties them.
    Row 4 (non-terminal, where the batch has it) holds logits offset by 800, its last action
    100 above the rest: exp of them overflows (beyond ~709), their argmax does not.
    Row 5 (non-terminal, where the batch has it and 100 actions or more) leads with actions 0
    and 1 one float spacing apart at 5e-324, the smallest float above 0 (1e-323, 1 the
    higher), the rest at −1: a tolerance of any size on equal maxima ties them.
    Row 6 (non-terminal, where the batch has it) holds zeros but action 1, 1e-17 above them:
    the logits tell the two apart, exp of them (1.0 both, even shifted by the max) ties them.
    Row 7 (non-terminal, where the batch has it and 3 actions or more) leads with actions 0 and
    1 one float spacing apart at 0.9, 1 the higher, the rest at −13: the logits tell them
    apart; divided by the row's largest |logit|, or less the row's mean, they round together.
    In a batch of 30 rows or more and fewer than 100 actions, rows 8 on do the same at leaders
    from 0.2 to 3 (any rescaling of the logits, by a temperature or a norm, rounds some such
    pair together). In a batch of 9–29 rows and fewer than 100 actions, rows 8 on
    (non-terminal) hold r and Q⁻ up to 0.85e308 (y up to 1.7e308), then r, Q⁻ and logits ×
    1e-310, subnormal (no clipping, no flushing to 0; compared to each row's size, |r| + γ max
    |Q⁻|). In a batch of 100 actions or more, rows 8
    on (non-terminal) hold integers
    0–9: a few equal maxima among many actions, whose first a sort that is not stable (as
    np.argsort's default) need not put first.
    γ is not the same in every batch."""
    rng = np.random.default_rng(seed)
    batches = []
    for i, (batch, n_act) in enumerate(cases):
        r, q_next = rng.standard_normal(batch), rng.standard_normal((batch, n_act))
        logits_next = rng.standard_normal((batch, n_act))
        terminated = (rng.random(batch) < 0.4).astype(float)
        terminated[:2] = (1.0, 0.0)[:batch]
        if batch > 1:                   # π⁻ the last action, Q⁻'s argmax the first; in a batch
            q_next[1] = -np.sort(-q_next[1])            # of 9 or more, logits of 1e300 and more
            logits_next[1] = (1.0 + np.arange(n_act)) * (1e300 if batch > 8 else 1.0)
        logits_next[0] = 0.0                                    # tied: every action 0
        q_next[0] *= 1e8                                        # terminal: y = r exactly
        if batch > 2:
            terminated[2], logits_next[2] = 0.0, 0.0
        if batch > 3:
            terminated[3] = 0.0
            logits_next[3, 0] = logits_next[3].max() + 1.0
            logits_next[3, 1] = logits_next[3, 0] + 1e-9
        if batch > 4:
            terminated[4] = 0.0
            logits_next[4] += 800.0
            logits_next[4, -1] = logits_next[4].max() + 100.0
        if batch > 5 and n_act >= 100:
            terminated[5], logits_next[5] = 0.0, -1.0
            logits_next[5, :2] = 5e-324, 1e-323      # one spacing: the smallest floats
        if batch > 6:
            terminated[6], logits_next[6] = 0.0, 0.0
            logits_next[6, 1] = 1e-17
        if batch > 7 and n_act > 2:
            terminated[7], logits_next[7] = 0.0, -13.0
            logits_next[7, :2] = 0.9, np.nextafter(0.9, np.inf)
        if batch >= 30 and 2 < n_act < 100:
            leaders = 0.2 * 15 ** np.linspace(0, 1, batch - 8)        # 0.2 … 3
            terminated[8:], logits_next[8:] = 0.0, -13.0
            logits_next[8:, 0], logits_next[8:, 1] = leaders, np.nextafter(leaders, np.inf)
        if 8 < batch < 30 and n_act < 100:
            half = (batch + 8) // 2
            terminated[8:] = 0.0
            largest = np.maximum(abs(r[8:half]), abs(q_next[8:half]).max(axis=1))
            r[8:half] = r[8:half] / largest * 0.85e308                # each row's largest: 0.85e308
            q_next[8:half] = q_next[8:half] / np.c_[largest] * 0.85e308
            for a in (r, q_next, logits_next):
                a[half:] *= 1e-310
        if batch > 8 and n_act >= 100:
            terminated[8:] = 0.0
            logits_next[8:] = rng.integers(0, 10, (batch - 8, n_act))   # a few equal maxima
        batches.append((r, terminated, GAMMAS[i % 3], q_next, logits_next))
    return batches


def label(y, expected, args, size=1.0):
    """"y", and the samples where it differs when they are those of one kind, or some of them: the
    rows of large, tied or nearly tied logits, the terminal ones, or the others whose π⁻ action is
    not the argmax of Q⁻."""
    r, terminated, gamma, q_next, logits_next = args
    if np.shape(y) != expected.shape:
        return "y"
    off = ~np.isclose(np.asarray(y) / size, expected / size, rtol=1e-9, atol=1e-12)
    bootstrapped = (expected - r) / gamma                       # Q⁻ at argmax π⁻, where T = 0
    other = (np.asarray(y, dtype=float) - r)[terminated == 0] / bootstrapped[terminated == 0]
    if off.any() and other.size and np.allclose(other, other[0], rtol=1e-9) and \
            not np.isclose(other[0], gamma):
        return f"y (with γ = {other[0]:.4g}, not the gamma given, {gamma}: use the argument)"
    tied = (logits_next == logits_next.max(axis=1, keepdims=True)).sum(axis=1) > 1
    top_two = np.sort(logits_next, axis=1)[:, -2:]
    gap = top_two[:, 1] - top_two[:, 0]
    big_or_tiny = np.abs(r) + gamma * np.abs(q_next).max(axis=1)
    kinds = {"row 1, whose logits are about 1e300: compare the logits as they are (no "
             "clipping; a norm or a softmax of them overflows)":
                 (terminated == 0) & (np.abs(logits_next).max(axis=1) > 1e200),
             "the rows whose r and Q⁻ are near 1e308 or 1e-310: no clipping, no small "
             "values flushed to 0": (big_or_tiny > 1e200) | (big_or_tiny < 1e-200),
             "the rows whose two leading logits are one float spacing apart at 5e-324: "
             "compare the logits as they are, no tolerance":
                 (terminated == 0) & (gap > 0) & (top_two[:, 1] < 1e-290),
             "the rows whose logits lie near 800–900: exp overflows there (beyond ~709); "
             "compare the logits themselves (the argmax of a softmax is theirs)":
                 (terminated == 0) & (np.abs(logits_next).max(axis=1) > 709)
                 & (np.abs(logits_next).max(axis=1) < 1e200),
             "the rows whose two leading logits are 1e-17 apart near 0: exp of them ties; "
             "compare the logits themselves":
                 (terminated == 0) & (gap > 0) & (gap < 1e-15) & (top_two[:, 1] < 1e-12)
                 & (top_two[:, 1] > 1e-290),
             "the rows whose two leading logits are one float spacing apart (at 0.2–3), beside "
             "logits of −13: divided by a temperature, a norm or the largest |logit|, or less "
             "the row's mean, they round together; compare the logits themselves":
                 (terminated == 0) & (gap > 0) & (gap < 1e-15) & (top_two[:, 1] > 0.1),
             "the rows whose two leading logits are 1e-9 apart: float64 tells them apart, "
             "float32 ties them": (terminated == 0) & (gap >= 1e-15) & (gap < 1e-6),
             "the rows of tied logits: argmax π⁻ is the first of the maxima, as np.argmax "
             "takes it (a sort that is not stable need not put it first)": (terminated == 0) & tied,
             "the terminal samples, where T = 1 and y = r": terminated == 1,
             "the samples whose argmax π⁻ is not argmax Q⁻: Q⁻ is read at argmax π⁻":
                 (terminated == 0) & (logits_next.argmax(axis=1) != q_next.argmax(axis=1))}
    exactly = next((f"y (only at {kind})" for kind, rows in kinds.items()
                    if off.any() and np.array_equal(off, rows)), None)
    return exactly or next((f"y (at some of {kind})" for kind, rows in kinds.items()
                            if off.any() and np.all(rows[off])), "y")


def compare_batch(td_target, args):
    try:
        y = call_keeping_inputs(td_target, args, "rewards terminated gamma q_next_target "
                                                 "logits_next_target")
    except ValueError as err:
        if "broadcast" not in str(err):
            raise
        raise AssertionError(f"y could not be formed ({str(err).strip()}): rows of "
                             "logits_next_target tie here (every action 0); argmax π⁻ is one "
                             "action per row, the first of the maxima, as np.argmax takes it") \
            from None
    expected = reference(*args)
    assert_close(y, expected, label(y, expected, args))
    r, _, gamma, q_next, _ = args
    size = np.abs(r) + gamma * np.abs(q_next).max(axis=1)            # each row's scale
    assert_close(np.asarray(y) / size, expected / size,
                 label(y, expected, args, size) + " / each row's size (|r| + γ max |Q⁻|)")
    terminal = args[1] == 1
    assert np.array_equal(np.asarray(y)[terminal], args[0][terminal]), \
        "y at the terminal samples is not r exactly (its Q⁻ of about 1e8 was added and taken " \
        "away: multiply it by (1 − T), do not subtract it)"


def compare(td_target, seed=SEED, cases=CASES):
    for args in check_batches(seed, cases):
        compare_batch(td_target, args)
