"""The check of ex15: the new policy's layout and copies, and the greedy actions by the forward
pass written out, also where two actions are 1e-9 apart, through the bias and through the
weights (float64 tells them apart, float32 ties them), where two are 1e-17 apart near 0 (exp of
them ties) and one float spacing apart at 5e-324 (no tolerance); a batch of one observation
gets an array of shape (1,), a head of one action actions 0."""

import numpy as np

from checking import assert_close, call_again_changed, same_bits

NAME = "policy from a flat head on a frozen encoder"
FUNCTIONS = ("with_head", "act")
SEED = 15
# (n_obs, d, n_actions, the head's key order): the order the vector is cut in is the dict's,
# which need not be sorted ("b0" before "W0": sorted would put W0 first)
CASES = ((3, 5, 4, ("W0", "b0")), (2, 6, 3, ("b0", "W0")), (2, 3, 200, ("W0", "b0")))


def reference_act(theta_s, theta_a, obs):
    """argmax of the logits, observation by observation, the layers written out."""
    actions = []
    for o in obs:
        s_bar = np.tanh(o @ theta_s["W"] + theta_s["b"])
        logits = [float(s_bar @ theta_a["W0"][:, a] + theta_a["b0"][a])
                  for a in range(theta_a["b0"].size)]
        actions.append(max(range(len(logits)), key=lambda a: logits[a]))
    return np.array(actions)


def nearly_tied(head):
    """A copy of ``head`` whose actions 0 and 1 lead the others by about 10 and are 1e-9 apart,
    1 the higher: in float64 argmax picks 1; in float32 (a spacing of ~1e-6 at 10) they tie."""
    near = {k: v.copy() for k, v in head.items()}
    near["W0"][:, 1] = near["W0"][:, 0]
    near["b0"][0] += 10.0
    near["b0"][1] = near["b0"][0] + 1e-9
    return near


def nearly_tied_weights(head):
    """A copy of ``head`` whose actions 0 and 1 lead by about 10, with equal biases and
    weights W0[:, 1] = W0[:, 0] (1 + 1e-8): their logits are 1e-8 s̄·W0[:, 0] apart, 1 the
    higher where that is positive; float32 weights (a spacing of ~1e-7) tie them."""
    near = {k: v.copy() for k, v in head.items()}
    near["b0"][0] += 10.0
    near["b0"][1] = near["b0"][0]
    near["W0"][:, 1] = near["W0"][:, 0] * (1 + 1e-8)
    return near


def tied_at_zero(head):
    """A copy of ``head`` with W0 = 0 and b0 = [0, 1e-17, −1, ...]: every logit row is b0,
    action 1 leads action 0 by 1e-17; exp of the two (1.0 both, shifted by the max or not)
    ties them."""
    near = {k: np.zeros_like(v) for k, v in head.items()}
    near["b0"][1], near["b0"][2:] = 1e-17, -1.0
    return near


def saturated_integer_policy(rng, n_act, order, n_obs=8, d=6):
    """A policy whose logits are small integers, and 40 observations: encoder weights ±100 and
    biases ±50 on observations ±1 put every pre-activation 50 or more from 0, so s̄ is ±1
    exactly (tanh, float32 or float64); head weights −1, 0 or 1 and biases 0–2 (in ``order``)
    give logits of integers from −d to d + 2, a few of them equal at each row's maximum."""
    encoder = {"W": (100 * rng.choice([-1, 1], (n_obs, d))).astype(np.float32),
               "b": (50 * rng.choice([-1, 1], d)).astype(np.float32)}
    draws = {"W0": lambda: rng.integers(-1, 2, (d, n_act)), "b0": lambda: rng.integers(0, 3, n_act)}
    head = {k: draws[k]().astype(float) for k in order}
    return {"encoder": encoder, "head": head}, rng.choice([-1, 1], (40, n_obs)).astype(np.float32)


def compare_integer_logits(act, rng, cases):
    """The greedy actions where each row's logits are small integers with a few equal maxima
    (saturated_integer_policy, one policy per case): the first of them, as np.argmax takes it."""
    for _, _, n_act, order in cases:
        policy, obs = saturated_integer_policy(rng, n_act, order)
        expected = reference_act(policy["encoder"], policy["head"], obs)
        actions = np.asarray(act(policy, obs))
        call_again_changed(act, (policy, obs))        # obs refilled in place: their actions
        assert np.array_equal(actions, expected), (
            f"actions (logits of small integers over {n_act} actions, a few equal at each row's "
            f"maximum): {np.sum(actions != expected)} of 40 wrong; the first of equal maxima, "
            "as np.argmax takes it (a sort that is not stable need not put it first)")


def tied_at_tiny(head):
    """A copy of ``head`` with W0 = 0 and b0 = [5e-324, 1e-323, −1, ...]: action 1 leads action
    0 by one float spacing at the smallest float above 0 (equal means equal: no tolerance)."""
    near = {k: np.zeros_like(v) for k, v in head.items()}
    near["b0"][:2], near["b0"][2:] = (5e-324, 1e-323), -1.0
    return near


def compare_two_encoders(act, rng):
    """act of two policies with other encoders on the same observations (the same array):
    each gets its own features (nothing kept from one call for the next)."""
    obs = rng.standard_normal((12, 3)).astype(np.float32)
    head = {"W0": rng.standard_normal((4, 5)), "b0": rng.standard_normal(5)}
    for _ in range(2):
        encoder = {"W": rng.standard_normal((3, 4)).astype(np.float32),
                   "b": rng.standard_normal(4).astype(np.float32)}
        actions = np.asarray(act({"encoder": encoder, "head": head}, obs))
        expected = reference_act(encoder, head, obs)
        assert np.array_equal(actions, expected), (
            f"actions of a second policy on the same observations: {np.sum(actions != expected)}"
            " of 12 wrong (each policy's own encoder: no features kept from an earlier call)")


def compare_one_action(act, rng):
    """A head of one action: every observation's action is 0 (the argmax over the actions
    axis, not the batch's)."""
    policy = {"encoder": {"W": rng.standard_normal((3, 4)).astype(np.float32),
                          "b": rng.standard_normal(4).astype(np.float32)},
              "head": {"W0": rng.standard_normal((4, 1)), "b0": rng.standard_normal(1)}}
    actions = act(policy, rng.standard_normal((5, 3)).astype(np.float32))
    assert np.shape(actions) == (5,) and np.array_equal(actions, np.zeros(5)), (
        f"act on a head of one action: {actions!r}, expected [0 0 0 0 0] (the argmax over "
        "the actions axis: do not squeeze the logits)")


def compare_one_observation(act, policy, obs, expected):
    """act on a batch of one observation (B = 1): still an np.intp array of shape (1,)."""
    shape = np.shape(act(policy, obs))
    dropped = " (a 0-d array: keep the batch axis, do not squeeze it)" if shape == () else ""
    assert shape == (1,), f"act on one observation (B = 1) must return (1,), got {shape}{dropped}"
    assert np.array_equal(act(policy, obs), expected), "the action of one observation (B = 1)"


def compare(with_head, act, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for n_obs, d, n_act, order in cases:
        theta_s = {"W": rng.standard_normal((n_obs, d)).astype(np.float32),
                   "b": rng.standard_normal(d).astype(np.float32)}
        theta_s["b"][0] = -0.0                            # bit-identical keeps its sign
        shapes = {"W0": (d, n_act), "b0": (n_act,)}
        head = {k: rng.standard_normal(shapes[k]).astype(np.float32) for k in order}
        policy = {"encoder": theta_s, "head": head}
        frozen = {k: v.copy() for k, v in theta_s.items()}
        old_head = {k: v.copy() for k, v in head.items()}
        vec = rng.standard_normal(d * n_act + n_act)      # CMA-ES's vector, float64
        kept = vec.copy()
        new = with_head(policy, vec)
        expected_head, start = {}, 0
        for k in order:                                   # the dict's order, row by row
            size = int(np.prod(shapes[k]))
            expected_head[k] = kept[start:start + size].reshape(shapes[k])
            start += size
        for k in frozen:
            mine = new["encoder"][k]
            assert mine.dtype == frozen[k].dtype, \
                f"encoder[{k!r}] has dtype {mine.dtype}: keep θ_s's, {frozen[k].dtype}"
            assert np.array_equal(mine, frozen[k]), f"encoder[{k!r}] is not bit-identical to θ_s"
            assert same_bits(mine, frozen[k]), (f"encoder[{k!r}] is not bit-identical to θ_s "
                                                "(a −0.0 became +0.0: copy, do not add 0)")
            assert not np.shares_memory(mine, theta_s[k]), f"encoder[{k!r}] aliases θ_s: copy it"
        for k in head:
            assert np.array_equal(policy["head"][k], old_head[k]), "the given policy's head changed"
        assert list(policy) == ["encoder", "head"] and list(policy["encoder"]) == list(frozen), \
            f"the given policy changed: its keys are now {list(policy)}, its encoder's " \
            f"{list(policy['encoder'])} (the given policy must not change)"
        other = with_head(policy, vec + 0.5)
        assert not any(np.shares_memory(other["encoder"][k], new["encoder"][k]) for k in frozen), \
            "two new policies share their encoder's arrays: copy θ_s for each (nothing done to " \
            "one policy may reach another)"
        assert list(new["head"]) == list(order), (f"the new head's keys are {list(new['head'])}: "
                                                  f"keep policy['head']'s order {list(order)} "
                                                  "(a head is read back into a vector in it)")
        vec += 1.0                                        # CMA-ES moves its vector
        for k, v in expected_head.items():
            assert not np.shares_memory(new["head"][k], vec), f"head[{k!r}] is a view of theta_a"
            mine = np.asarray(new["head"][k])
            assert mine.dtype == np.float64, \
                f"head[{k!r}] has dtype {mine.dtype}: keep the vector's dtype, float64"
            assert_close(mine, v, f"head[{k!r}] (cut in the head's key order {order}, row by row)")
        obs = rng.standard_normal((40, n_obs)).astype(np.float32)
        actions = act(new, obs)
        expected = reference_act(frozen, expected_head, obs)
        assert isinstance(actions, np.ndarray) and actions.dtype == np.intp, \
            ("act must return an array of np.argmax's np.intp, got "
             + (f"an array of dtype {actions.dtype}" if isinstance(actions, np.ndarray)
                else f"a {type(actions).__name__}")
             + (" (a smaller integer type wraps past its range)" if isinstance(actions, np.ndarray)
                and np.issubdtype(actions.dtype, np.integer) else ""))
        assert np.shape(actions) == (40,), f"act must return (B,) = (40,), got {np.shape(actions)}"
        assert np.array_equal(np.asarray(actions), expected), \
            f"actions: {np.sum(np.asarray(actions) != expected)} of 40 wrong"
        compare_one_observation(act, new, obs[:1], expected[:1])
        for near, what, why in (
                (nearly_tied(expected_head), "actions 0 and 1 are 1e-9 apart, 1 the higher",
                 "in the head's float64 the logits tell them apart, in float32 they tie"),
                (nearly_tied_weights(expected_head), "W0[:, 1] = W0[:, 0] (1 + 1e-8), equal biases",
                 "the logits in the head's float64 (its weights too) tell actions 0 and 1 apart, "
                 "float32 weights tie them"),
                (tied_at_zero(expected_head), "W0 = 0, b0 = [0, 1e-17, −1, ...]",
                 "logits 1e-17 apart near 0: exp of them ties; compare the logits themselves"),
                (tied_at_tiny(expected_head), "W0 = 0, b0 = [5e-324, 1e-323, −1, ...]",
                 "equal means equal: no tolerance on the maxima"),
                ({k: np.zeros_like(v) for k, v in expected_head.items()}, "W0 = 0, b0 = 0",
                 "every action ties: the first of the maxima, as np.argmax takes it (a sort "
                 "need not keep the first of equal keys)")):
            actions = np.asarray(act({"encoder": {k: v.copy() for k, v in frozen.items()},
                                      "head": near}, obs))
            expected = reference_act(frozen, near, obs)
            assert np.array_equal(actions, expected), (
                f"actions ({what}): {np.sum(actions != expected)} of 40 wrong; {why}")
        for k in frozen:
            assert np.array_equal(theta_s[k], frozen[k]), f"θ_s[{k!r}] changed"
    compare_integer_logits(act, rng, cases)
    compare_one_action(act, rng)
    compare_two_encoders(act, rng)
