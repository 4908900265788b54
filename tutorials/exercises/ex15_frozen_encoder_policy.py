"""Exercise 15 — a policy from CMA-ES's flat θ_a, on the frozen encoder θ_s.

CMA-ES proposes the head as one vector; the policy is
π(o) = h(g(o; θ_s); θ_a) ([dB20] sec. 4.1), with the encoder θ_s frozen
after the switch (sec. 4.4). A policy here is a dict
{"encoder": θ_s (dict of arrays), "head": θ_a (dict of arrays)}. Task:

``with_head(policy, theta_a)`` — return a NEW policy whose encoder holds
**copies** of θ_s, bit-identical (same values, same dtype: float32 here),
and whose head is the vector ``theta_a`` (N,) cut, in key order, each array
row by row, into **copies** shaped like ``policy["head"]`` (in the
vector's dtype, float64). The given policy
must not change, and nothing done later to the new policy or to the vector
(CMA-ES changes it in place) may reach the other.

``act(policy, obs)`` — the greedy actions argmax_a h(g(o; θ_s); θ_a)_a for a
batch obs (B, n_obs): an int array (B,). Use ``encode`` and ``head_logits``.

Run ``python ex15_frozen_encoder_policy.py`` to check against the layout and
the forward pass written out in ``check`` (exit code 0 on PASS, 1 on FAIL).
"""

import sys

import numpy as np

from checking import assert_close, run_check


def encode(theta_s, obs):
    """g(o; θ_s) = tanh(o W + b): (B, n_obs) → (B, d)."""
    return np.tanh(obs @ theta_s["W"] + theta_s["b"])


def head_logits(theta_a, features):
    """h(s̄; θ_a) = s̄ W0 + b0: (B, d) → (B, n_actions)."""
    return features @ theta_a["W0"] + theta_a["b0"]


def with_head(policy, theta_a):
    # ---- your code here: return the new policy ----
    raise NotImplementedError


def act(policy, obs):
    # ---- your code here: return the (B,) greedy actions ----
    raise NotImplementedError


def reference_act(theta_s, theta_a, obs):
    """argmax of the logits, observation by observation, the layers written out."""
    actions = []
    for o in obs:
        s_bar = np.tanh(o @ theta_s["W"] + theta_s["b"])
        logits = [float(s_bar @ theta_a["W0"][:, a] + theta_a["b0"][a])
                  for a in range(theta_a["b0"].size)]
        actions.append(max(range(len(logits)), key=lambda a: logits[a]))
    return np.array(actions)


def check(make=with_head, greedy=act) -> bool:
    def compare():
        rng = np.random.default_rng(15)
        for n_obs, d, n_act in ((3, 5, 4), (2, 6, 3)):
            theta_s = {"W": rng.standard_normal((n_obs, d)).astype(np.float32),
                       "b": rng.standard_normal(d).astype(np.float32)}
            head = {"W0": rng.standard_normal((d, n_act)).astype(np.float32),
                    "b0": rng.standard_normal(n_act).astype(np.float32)}
            policy = {"encoder": theta_s, "head": head}
            frozen = {k: v.copy() for k, v in theta_s.items()}
            old_head = {k: v.copy() for k, v in head.items()}
            vec = rng.standard_normal(d * n_act + n_act)      # CMA-ES's vector, float64
            kept = vec.copy()
            new = make(policy, vec)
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
            actions = greedy(new, obs)
            expected = reference_act(frozen, expected_head, obs)
            assert np.shape(actions) == (40,), f"act must return (B,) = (40,), got {np.shape(actions)}"
            assert np.array_equal(np.asarray(actions), expected), \
                f"actions: {np.sum(np.asarray(actions) != expected)} of 40 wrong"
            for k in frozen:
                assert np.array_equal(theta_s[k], frozen[k]), f"θ_s[{k!r}] changed"
    return run_check("policy from a flat head on a frozen encoder", compare)


if __name__ == "__main__":
    sys.exit(0 if check() else 1)
