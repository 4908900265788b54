"""The check of ex16: the loss (a number) against the sum written out (a log-softmax shifted by
each row's maximum, finite for any offset and any gap within a row), the gradients against
central finite differences of it; the inputs left as they were; and, against the gradients
written out, a student whose logits lie 1e300 apart within a row (no floor on the
log-probabilities) and actions of probability e^−600 and e^−736, subnormal (no small values
flushed to 0)."""

import math

import numpy as np

from checking import (assert_allclose, assert_close, assert_close_fd, call_keeping_inputs,
                      numeric_gradient)

NAME = "distilled head gradient"
FUNCTIONS = ("distill_loss_and_grad",)
SEED = 16
# (B, d, K, τ, Q scale, offset, gap): Q = N(0, 1)·scale + scale, plus offset·(b + 1) on row b,
# and offset + gap·a on the student's b_a: with offset 1000 exp overflows unless each row's
# maximum is subtracted first. Gap 1000 puts the student's logits 1000s apart within a row,
# τ = 0.002 the teacher's Q/τ: where a row's values lie over ~745 apart its smaller
# probabilities underflow to 0, and np.log of a softmax is −inf there (a log-softmax is not).
# [, row shift]: the first feature set to shift·b on row b, W's first row to 1, so that the
# student's logits of row b are shifted by shift·b: rows 1000s apart, the same gaps within each
CASES = ((6, 4, 3, 0.5, 1.0, 0.0, 0.0), (1, 3, 5, 2.0, 3.0, 0.0, 0.0),
         (9, 2, 4, 40.0, 100.0, 0.0, 0.0), (5, 3, 4, 1.0, 3.0, 1000.0, 0.0),
         (5, 3, 4, 1.0, 3.0, 0.0, 1000.0), (5, 3, 4, 0.002, 3.0, 0.0, 0.0),
         (4, 3, 3, 1.0, 2.0, 0.0, 0.0, 400.0),
         (5, 3, 4, 1e-300, 1e-300, 0.0, 0.0))   # τ = 1e-300 on Q of 1e-300: no floor on τ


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


def gaps(features, q_teacher, tau, W, b) -> str:
    """The FAIL line's words for the rows whose values lie more than 745 apart (exp underflows
    to 0 below the row's maximum): the teacher's Q/τ, the student's logits."""
    far = [who for who, z in (("Q/τ", q_teacher / tau), ("the student's logits", features @ W + b))
           if np.any(np.ptp(z, axis=1) > 745)]
    return f", {' and '.join(far)} over 745 apart within a row" if far else ""


def log_of_softmax(features, q_teacher, tau, W, b):
    """The loss of a known mistake: np.log of each softmax (shifted by its row's maximum),
    −inf where a probability underflows to 0."""
    def softmax(z):
        e = np.exp(z - z.max(axis=1, keepdims=True))
        return e / e.sum(axis=1, keepdims=True)
    p, p_s = softmax(q_teacher / tau), softmax(features @ W + b)
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.sum(p * (np.log(p) - np.log(p_s))) / len(features))


def loss_note(mine, args) -> str:
    """What the FAIL line adds when the loss is inf or nan just as np.log of a softmax is."""
    try:
        if np.all(np.isfinite(mine)) or not np.allclose(mine, log_of_softmax(*args),
                                                        equal_nan=True):
            return ""
    except (TypeError, ValueError):
        return ""
    return (": np.log of a softmax is log 0 = −inf where a probability underflows; take a "
            "log-softmax, z − max z − log Σ exp(z − max z)")


def gradients(features, q_teacher, tau, W, b):
    """∂L/∂W and ∂L/∂b row by row: ∂L/∂z_b = (π'(·|s̄_b) − π(·|s̄_b)) / B."""
    dz = []
    for s_bar, q in zip(features, q_teacher):
        teacher = log_softmax_row([v / tau for v in q])
        student = log_softmax_row(list(s_bar @ W + b))
        dz.append([(math.exp(s) - math.exp(t)) / len(features) for t, s in zip(teacher, student)])
    dz = np.array(dz)
    return features.T @ dz, dz.sum(axis=0)


def compare_extremes(distill_loss_and_grad, rng):
    """The student's logits 1e300 apart within a row (the log-probabilities as they come, down
    to −3e300: no floor), and a student and a teacher whose actions 1–3 have probabilities of
    about e^−600 (∂L/∂z of about 1e-261 there: no small values flushed to 0; compared relatively,
    action 0's, 1 − 1e-261, rounds too coarsely for that), then of about e^−736 (∂L/∂z of
    about 1e-321, subnormal: compared to within ten spacings of the smallest float, 5e-323),
    against the loss and the gradients written out."""
    features, W = rng.standard_normal((5, 3)), rng.standard_normal((3, 4))
    q_teacher, b = rng.standard_normal((5, 4)) * 3.0, 1e300 * np.arange(4.0)
    args = (features, q_teacher, 1.0, W, b)
    mine, dW, db = call_keeping_inputs(distill_loss_and_grad, args, "features q_teacher tau W b")
    where = "the student's logits 1e300 apart within a row: log-probabilities down to −3e300, " \
        "no floor"
    assert_close(mine, reference_loss(*args), f"loss ({where})")
    for name, grad, expected in zip(("dW", "db"), (dW, db), gradients(*args)):
        assert_close(grad, expected, f"{name} ({where})")
    for logits, teacher, size, atol in (((-600.0, -610.0, -620.0), (-620.0, -590.0, -630.0),
                                         "e^−600: ∂L/∂z of about 1e-261", 0.0),
                                        ((-736.0, -737.0, -738.0), (-760.0, -770.0, -780.0),
                                         "e^−736, subnormal: ∂L/∂z of about 1e-321", 5e-323)):
        W, b = rng.standard_normal((3, 4)) * 1e-3, np.array([0.0, *logits])
        q_teacher = np.array([0.0, *teacher]) + 1e-3 * rng.standard_normal((5, 4))
        args = (features, q_teacher, 1.0, W, b)
        mine, dW, db = call_keeping_inputs(distill_loss_and_grad, args,
                                           "features q_teacher tau W b")
        for name, grad, expected in zip(("dW", "db"), (dW, db), gradients(*args)):
            assert_allclose(np.asarray(grad)[..., 1:], expected[..., 1:], 1e-6, atol,
                            f"{name} of actions 1–3 (probabilities of about {size}, every value "
                            "as it comes, no small values flushed to 0)")


def compare(distill_loss_and_grad, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for batch, d, k, tau, q_scale, offset, gap, *row_shift in cases:
        features = rng.standard_normal((batch, d))
        q_teacher = rng.standard_normal((batch, k)) * q_scale + q_scale \
            + offset * np.arange(1, batch + 1)[:, None]
        W, b = rng.standard_normal((d, k)), rng.standard_normal(k) + offset + gap * np.arange(k)
        if row_shift:
            features[:, 0], W[0] = row_shift[0] * np.arange(batch), 1.0
        loss = lambda: reference_loss(features, q_teacher, tau, W, b)  # noqa: E731
        mine, dW, db = call_keeping_inputs(distill_loss_and_grad, (features, q_teacher, tau, W, b),
                                           "features q_teacher tau W b")
        what = (f"(B = {batch}, K = {k}, τ = {tau}{f', logits offset by {offset:g}' if offset else ''}"
                f"{gaps(features, q_teacher, tau, W, b)}"
                + (f", the student's logits of row b shifted by {row_shift[0]:g}·b: subtract each "
                   "row's own maximum" if row_shift else "") + ")")
        note = loss_note(mine, (features, q_teacher, tau, W, b))
        assert np.ndim(mine) == 0, (
            f"the loss has shape {np.shape(mine)}: return it as a number (a float or a 0-d "
            "array), the mean over the batch")
        assert_close(mine, loss(), f"loss {what}{note}")
        assert_close_fd(dW, numeric_gradient(loss, W), f"dW {what}")
        assert_close_fd(db, numeric_gradient(loss, b), f"db {what}")
    compare_extremes(distill_loss_and_grad, rng)
