"""Adam against Kingma & Ba's formula, clipping, and the replay buffer."""

import numpy as np
import pytest

from mini_drlcma.optim import Adam, clip_by_norm, clip_flat_by_norm
from mini_drlcma.replay import ReplayBuffer


def test_adam_matches_kingma_ba():
    rng = np.random.default_rng(0)
    p = {"w": rng.standard_normal((3, 2))}
    ref = p["w"].copy()
    m, v = np.zeros_like(ref), np.zeros_like(ref)
    lr, b1, b2, eps = 1e-2, 0.9, 0.999, 1e-4
    opt = Adam(p, lr=lr, betas=(b1, b2), eps=eps)
    for t in range(1, 6):
        g = rng.standard_normal((3, 2))
        opt.step(p, {"w": g})
        m = b1 * m + (1 - b1) * g
        v = b2 * v + (1 - b2) * g * g
        ref = ref - lr * (m / (1 - b1 ** t)) / (np.sqrt(v / (1 - b2 ** t)) + eps)
        np.testing.assert_allclose(p["w"], ref, rtol=1e-12, atol=1e-14)


def test_adam_on_a_flat_vector_equals_adam_on_the_dict():
    rng = np.random.default_rng(1)
    p = {"w": rng.standard_normal((3, 2)), "b": rng.standard_normal(4)}
    vec = np.concatenate([p["w"].ravel(), p["b"]])
    dict_opt, flat_opt = Adam(p, lr=1e-2), Adam(vec, lr=1e-2)
    for _ in range(4):
        g = {"w": rng.standard_normal((3, 2)), "b": rng.standard_normal(4)}
        dict_opt.step(p, g)
        flat_opt.step(vec, np.concatenate([g["w"].ravel(), g["b"]]))
    np.testing.assert_array_equal(vec, np.concatenate([p["w"].ravel(), p["b"]]))
    with pytest.raises(ValueError, match="shape"):
        flat_opt.step(vec, np.zeros(3))


def test_adam_minimises_quadratic():
    p = {"x": np.array([3.0, -2.0])}
    opt = Adam(p, lr=0.1)
    for _ in range(500):
        opt.step(p, {"x": 2 * p["x"]})
    assert np.abs(p["x"]).max() < 1e-2


def test_adam_rejects_mismatched_grads():
    p = {"w": np.zeros((2, 2))}
    opt = Adam(p)
    with pytest.raises(ValueError, match="keys"):
        opt.step(p, {"b": np.zeros(2)})
    with pytest.raises(ValueError, match="shape"):
        opt.step(p, {"w": np.zeros(3)})
    with pytest.raises(ValueError, match="lr"):
        Adam(p, lr=0)


def test_clip_by_norm_is_per_tensor():
    g = {"a": np.array([30.0, 40.0]), "b": np.array([3.0, 4.0])}
    c = clip_by_norm(g, 10.0)
    np.testing.assert_allclose(c["a"], [6.0, 8.0])
    np.testing.assert_array_equal(c["b"], g["b"])
    np.testing.assert_array_equal(g["a"], [30.0, 40.0])  # input untouched


def fill(buf, n, start=0):
    for i in range(start, start + n):
        buf.add(np.full(2, i), np.full(3, -i), float(i), np.full(2, i + 1), i % 2 == 0)


def test_replay_wraps_around_and_keeps_newest():
    buf = ReplayBuffer(5, obs_dim=2, action_shape=(3,))
    fill(buf, 7)
    assert len(buf) == 5
    assert sorted(buf.rewards) == [2.0, 3.0, 4.0, 5.0, 6.0]
    b = buf.sample(100, np.random.default_rng(0))
    assert b.obs.shape == (100, 2) and b.actions.shape == (100, 3)
    assert b.rewards.shape == (100,) and b.terminated.shape == (100,)
    assert b.obs.dtype == np.float64 and b.terminated.dtype == np.float64
    np.testing.assert_array_equal(b.next_obs[:, 0], b.obs[:, 0] + 1)  # rows stay aligned
    np.testing.assert_array_equal(b.terminated, (b.rewards % 2 == 0).astype(float))


def test_replay_discrete_actions_and_seeding():
    buf = ReplayBuffer(10, obs_dim=2, discrete=True)
    for i in range(10):
        buf.add(np.zeros(2), i % 3, 0.0, np.zeros(2), False)
    assert buf.actions.dtype == np.int64
    a = buf.sample(8, np.random.default_rng(5))
    b = buf.sample(8, np.random.default_rng(5))
    np.testing.assert_array_equal(a.actions, b.actions)




def test_replay_bad_input():
    buf = ReplayBuffer(4, obs_dim=2, action_shape=(3,))
    with pytest.raises(ValueError, match="empty"):
        buf.sample(1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="obs"):
        buf.add(np.zeros(3), np.zeros(3), 0.0, np.zeros(2), False)
    with pytest.raises(ValueError, match="action"):
        buf.add(np.zeros(2), np.zeros(2), 0.0, np.zeros(2), False)
    fill(buf, 1)
    with pytest.raises(ValueError, match="batch_size"):
        buf.sample(0, np.random.default_rng(0))


def test_flat_per_tensor_clipping_is_the_dict_clipping():
    from mini_drlcma.mlp import MLP, ParamVector
    params = ParamVector(MLP([3, 5, 2]).init(np.random.default_rng(0)))
    rng = np.random.default_rng(1)
    grads = {k: rng.standard_normal(v.shape) * scale
             for (k, v), scale in zip(params.views.items(), (10, 0.1, 3, 0.01, 50, 1))}
    np.testing.assert_allclose(clip_flat_by_norm(params.flat(grads), params, 1.0),
                               params.flat(clip_by_norm(grads, 1.0)), rtol=1e-12)
    assert params.weight_mask.sum() == 3 * 5 + 5 * 2          # the W entries only
