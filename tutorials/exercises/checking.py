"""What the exercises' checks share: the PASS/FAIL line, the comparisons with a reference
written in the check (a formula, a loop, or central finite differences), a call that
must leave its inputs as they were, the words for an answer off by a known factor, and
the student's own run of a check (``self_check``).

The checks themselves are in ``checks/``, one module per exercise, outside the files the
students fill in; grade.py runs the same checks in its own process."""

import copy
import importlib
import os
import traceback
from types import SimpleNamespace

import numpy as np


def self_check(exercise: str, *functions) -> int:
    """Run the check of ``exercise`` (``checks/<exercise>.py``) on the student's
    ``functions``, print its PASS or FAIL line; the exit code: 0 on PASS, 1 on FAIL."""
    check = importlib.import_module(f"checks.{exercise}")
    return 0 if run_check(check.NAME, lambda: check.compare(*functions)) else 1


def run_check(name: str, compare) -> bool:
    """Run ``compare()`` (which raises AssertionError on a mismatch); print PASS or FAIL."""
    passed, cause = outcome(compare)
    print(f"PASS {name}" if passed else f"FAIL {name}: {shorten(cause)}")
    return passed


def outcome(compare) -> tuple:
    """(passed, cause) of ``compare()``: the cause is "" on PASS, else the whole message.

    A stub that still raises NotImplementedError counts as FAIL, and so does *any*
    other exception raised by the student's code (KeyError, AttributeError,
    ZeroDivisionError, ...): its cause is one line naming the exception, its message
    and the line that raised it, never a traceback. An AssertionError's cause is its
    message: a first line naming the quantity, then the values that differ.
    """
    try:
        compare()
    except NotImplementedError:
        return False, "not implemented yet (fill in the blank)"
    except AssertionError as err:
        return False, f"AssertionError: {str(err).strip()}"
    except Exception as err:  # noqa: BLE001  a student's bug of any kind is a FAIL
        return False, one_line_cause(err)
    return True, ""


def one_line_cause(err: BaseException) -> str:
    """``err`` as one line: its type, the first line of its message, and where it was
    raised (file name and line number of the innermost frame; for an exception that
    crossed from the student's process, the frame it names in ``raised_at``)."""
    message = str(err).strip().split("\n", 1)[0]
    where = getattr(err, "raised_at", None)
    if where is None:
        frames = traceback.extract_tb(err.__traceback__)
        where = (os.path.basename(frames[-1].filename), frames[-1].lineno) if frames else None
    at = f" (at {where[0]} line {where[1]})" if where else ""
    return f"{type(err).__name__}: {message}{at}" if message else f"{type(err).__name__}{at}"


def shorten(message: str, limit: int = 300) -> str:
    """``message`` cut at the last line end before ``limit`` characters (never inside a
    line, so never inside a number); a first line longer than that is kept whole."""
    if len(message) <= limit:
        return message
    cut = message.rfind("\n", 0, limit)
    kept = message[:cut] if cut > 0 else message.split("\n", 1)[0]
    return kept + "\n  [...]" if len(kept) < len(message) else kept


def assert_close(mine, expected, what):
    """Agreement with a reference written out in the exercise (float64: rtol 1e-9)."""
    assert_allclose(mine, expected, 1e-9, 1e-12, what)


def assert_allclose(mine, expected, rtol, atol, what):
    """np.testing.assert_allclose, its message starting with ``what`` (so that a FAIL
    line names the quantity that differs); an answer of another shape than an array
    reference is told so, a 0-d answer to a reference of shape (1,) too, and an array
    answer to a reference that is a number (a number is asked for, not an array of it)."""
    if np.shape(mine) != np.shape(expected):
        raise AssertionError(f"{what} has shape {np.shape(mine)}, the reference "
                             f"{np.shape(expected)}")
    try:
        np.testing.assert_allclose(mine, expected, rtol=rtol, atol=atol)
    except AssertionError as err:
        details = str(err).strip().split("\n", 1)[-1]   # after "Not equal to tolerance ..."
        raise AssertionError(f"{what} differs from the reference (rtol {rtol:g}, atol {atol:g})"
                             f"\n{details}") from None


def call_keeping_inputs(function, args: tuple, names: str, changes: tuple = (), again=True):
    """``function(*args)``, which must leave its arguments as they were: AssertionError
    "changes NAME in place" for the first one it changed. ``names`` are the task's names of
    the arguments, in order, space-separated; those in ``changes`` are not compared (ex04's
    target, which the task changes; ex05's networks, which are not data). The reference
    is then computed from inputs the answer could not have changed. ``again``: the function
    is then called again with the arrays changed in place (``call_again_changed``)."""
    names = names.split()
    kept = {name: copy.deepcopy(arg) for name, arg in zip(names, args) if name not in changes}
    value = function(*args)
    for name, arg in zip(names, args):
        if name in kept and not same(arg, kept[name]):
            raise AssertionError(f"changes {name} in place (the task leaves its inputs as "
                                 "they were: compute into new arrays)")
    if again:
        returned = copy.deepcopy(value)
        call_again_changed(function, args)
        assert same(value, returned, 1e-9), ("a later call changed what this one returned (a "
                                             "buffer kept between calls): return new arrays at "
                                             "every call")
    return value


def call_again_changed(function, args: tuple, change=None) -> None:
    """Call ``function`` again on the same argument objects, their arrays changed in place
    (by ``change(args)``; by default each reversed along every axis, which keeps a row's
    probabilities, a symmetric matrix and integer indices what they were), as a training
    loop refills its buffers and an optimiser updates its parameters: the result must be
    the one of new arrays holding the same values (AssertionError if not: a result kept
    from the earlier call, by the arrays' identity). The arguments hold what they held
    before when it returns."""
    before = copy.deepcopy(args)
    (change or reverse_in_place)(args)
    copies = copy_keeping_layout(args)
    try:
        again, fresh = function(*args), function(*copies)
        agree = same((again, args), (fresh, copies), 1e-9)
    finally:
        fill_in_place(args, before)
    if not agree:
        raise AssertionError("called again with the same arrays, their values changed in "
                             "place since the last call, it returns what new arrays holding "
                             "those values do not get (a result kept from the last call?): "
                             "compute from what the arrays hold at this call")


def same(a, b, rtol=0.0) -> bool:
    """Whether ``a`` holds what ``b`` holds: arrays and numbers equal (with ``rtol``, equal to
    that relative tolerance: a sum may round otherwise when its arrays lie elsewhere in
    memory; what is not numbers, an rng or a network, then counts as the same), dicts with
    the same keys in the same order, lists, tuples and namespaces item by item."""
    if isinstance(a, SimpleNamespace):
        return isinstance(b, SimpleNamespace) and same(vars(a), vars(b), rtol)
    if isinstance(a, dict):
        return isinstance(b, dict) and list(a) == list(b) and \
            all(same(a[k], b[k], rtol) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and \
            all(same(x, y, rtol) for x, y in zip(a, b))
    if not rtol:
        return np.shape(a) == np.shape(b) and bool(np.array_equal(a, b))
    try:
        return np.shape(a) == np.shape(b) and bool(np.allclose(a, b, rtol=rtol, atol=0,
                                                               equal_nan=True))
    except TypeError:
        return True


def copy_keeping_layout(value):
    """A deep copy of ``value`` whose arrays are laid out in memory as the originals are (one
    held column by column stays so, as a view of a row-by-row copy: so it also crosses the
    grader's wire)."""
    if isinstance(value, np.ndarray):
        if value.flags.c_contiguous:
            return value.copy()
        order = np.argsort([-abs(step) for step in value.strides], kind="stable")
        return np.ascontiguousarray(value.transpose(order)).transpose(np.argsort(order))
    if isinstance(value, dict):
        return {k: copy_keeping_layout(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(map(copy_keeping_layout, value))
    return copy.deepcopy(value)


def reverse_in_place(value) -> None:
    """Reverse, in place, every writeable array in ``value`` (and in its dicts, lists and
    tuples) along all its axes; numbers in a dict or list change places. A namespace (a
    strategy's constants) is left as it is."""
    if isinstance(value, np.ndarray):
        if value.flags.writeable and value.dtype.kind in "biuf":
            value[...] = np.flip(value).copy()
    elif isinstance(value, (dict, list)):
        keys = list(value) if isinstance(value, dict) else list(range(len(value)))
        numbers = [k for k in keys if type(value[k]) in (int, float)]
        for k, v in zip(numbers, [value[k] for k in reversed(numbers)]):
            value[k] = v
        for k in keys:
            reverse_in_place(value[k])
    elif isinstance(value, tuple):
        for v in value:
            reverse_in_place(v)


def fill_in_place(value, source) -> None:
    """Make ``value`` hold, in place, what its deep copy ``source`` holds (arrays, numbers
    in dicts and lists, a generator's state; what ``reverse_in_place`` changes and a
    function may)."""
    if isinstance(value, np.ndarray):
        if value.flags.writeable:
            np.copyto(value, source)
    elif isinstance(value, np.random.Generator):
        value.bit_generator.state = source.bit_generator.state
    elif isinstance(value, (dict, list)):
        for k in (list(value) if isinstance(value, dict) else range(len(value))):
            if type(value[k]) in (int, float):
                value[k] = source[k]
            else:
                fill_in_place(value[k], source[k])
    elif isinstance(value, tuple):
        for v, s in zip(value, source):
            fill_in_place(v, s)


def same_bits(a, b) -> bool:
    """Whether arrays ``a`` and ``b`` are bit-identical: the same dtype, shape and bytes
    (np.array_equal counts −0.0 equal to 0.0; a copy made as ``v + 0.0`` turns one into the
    other)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def off_by_a_factor(mine, expected, known: dict) -> str:
    """What a FAIL line adds when the answer is the reference times a factor: the factor,
    and the mistake that gives it when it is one of ``known`` ({factor: the mistake})."""
    expected = np.asarray(expected, dtype=float)
    try:
        mine = np.asarray(mine, dtype=float)
    except (TypeError, ValueError):
        return ""
    if mine.shape != expected.shape or not np.any(expected):
        return ""
    factor = float(np.vdot(mine, expected) / np.vdot(expected, expected))
    if abs(factor - 1) < 1e-3 or not np.allclose(mine, factor * expected, rtol=1e-4, atol=1e-9):
        return ""
    why = next((f": {text}" for f, text in known.items() if abs(factor - f) < 1e-3 * abs(f)), "")
    return f" ({factor:.4g} × the reference{why})"


def numeric_gradient(loss, array, eps=1e-6):
    """Central finite differences of the scalar ``loss()`` w.r.t. ``array`` (changed in
    place and restored)."""
    grad = np.zeros_like(array)
    for i in np.ndindex(array.shape):
        keep = array[i]
        array[i] = keep + eps
        up = loss()
        array[i] = keep - eps
        down = loss()
        array[i] = keep
        grad[i] = (up - down) / (2 * eps)
    return grad


def assert_close_fd(mine, numeric, what):
    """Agreement with a finite-difference gradient (float64, step 1e-6)."""
    assert_allclose(mine, numeric, 1e-5, 1e-7, what)
