"""The check of ex15: the new policy's layout and copies, and the greedy actions by the
forward pass written out."""

import numpy as np

from checking import assert_close

NAME = "policy from a flat head on a frozen encoder"
FUNCTIONS = ("with_head", "act")
SEED = 15
CASES = ((3, 5, 4), (2, 6, 3))                  # (n_obs, d, n_actions)


def reference_act(theta_s, theta_a, obs):
    """argmax of the logits, observation by observation, the layers written out."""
    actions = []
    for o in obs:
        s_bar = np.tanh(o @ theta_s["W"] + theta_s["b"])
        logits = [float(s_bar @ theta_a["W0"][:, a] + theta_a["b0"][a])
                  for a in range(theta_a["b0"].size)]
        actions.append(max(range(len(logits)), key=lambda a: logits[a]))
    return np.array(actions)


def compare(with_head, act, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    for n_obs, d, n_act in cases:
        theta_s = {"W": rng.standard_normal((n_obs, d)).astype(np.float32),
                   "b": rng.standard_normal(d).astype(np.float32)}
        head = {"W0": rng.standard_normal((d, n_act)).astype(np.float32),
                "b0": rng.standard_normal(n_act).astype(np.float32)}
        policy = {"encoder": theta_s, "head": head}
        frozen = {k: v.copy() for k, v in theta_s.items()}
        old_head = {k: v.copy() for k, v in head.items()}
        vec = rng.standard_normal(d * n_act + n_act)      # CMA-ES's vector, float64
        kept = vec.copy()
        new = with_head(policy, vec)
        expected_head = {"W0": kept[:d * n_act].reshape(d, n_act), "b0": kept[d * n_act:]}
        for k in frozen:
            mine = new["encoder"][k]
            assert mine.dtype == frozen[k].dtype and np.array_equal(mine, frozen[k]), \
                f"encoder[{k!r}] is not bit-identical to θ_s (dtype {mine.dtype})"
            assert not np.shares_memory(mine, theta_s[k]), f"encoder[{k!r}] aliases θ_s: copy it"
        for k in head:
            assert np.array_equal(policy["head"][k], old_head[k]), "the given policy's head changed"
        vec += 1.0                                        # CMA-ES moves its vector
        for k, v in expected_head.items():
            assert not np.shares_memory(new["head"][k], vec), f"head[{k!r}] is a view of theta_a"
            assert_close(new["head"][k], v, f"head[{k!r}] (key order, row by row)")
        obs = rng.standard_normal((40, n_obs)).astype(np.float32)
        actions = act(new, obs)
        expected = reference_act(frozen, expected_head, obs)
        assert np.shape(actions) == (40,), f"act must return (B,) = (40,), got {np.shape(actions)}"
        assert np.array_equal(np.asarray(actions), expected), \
            f"actions: {np.sum(np.asarray(actions) != expected)} of 40 wrong"
        for k in frozen:
            assert np.array_equal(theta_s[k], frozen[k]), f"θ_s[{k!r}] changed"
