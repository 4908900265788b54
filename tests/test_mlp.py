"""Gradient checks of the MLP and losses against central finite differences."""

import zlib

import numpy as np
import pytest

from mini_drlcma.losses import huber, l2_penalty, softmax_cross_entropy, squared_error
from mini_drlcma.mlp import MLP, flatten, layer_norm, unflatten


def numeric_grad(f, x, h=1e-6):
    """Central finite differences of scalar f() w.r.t. array x (perturbed in place)."""
    g = np.zeros_like(x)
    it = np.nditer(x, flags=["multi_index"])
    for _ in it:
        i = it.multi_index
        old = x[i]
        x[i] = old + h
        fp = f()
        x[i] = old - h
        fm = f()
        x[i] = old
        g[i] = (fp - fm) / (2 * h)
    return g


def rel_err(a, b):
    return np.max(np.abs(a - b) / np.maximum(1e-8, np.abs(a) + np.abs(b)))


SHAPES = [[3, 5, 2], [2, 7, 6, 4], [4, 3]]


@pytest.mark.parametrize("sizes", SHAPES)
@pytest.mark.parametrize("activation", ["tanh", "relu", "identity"])
@pytest.mark.parametrize("layer_norm", [True, False])
@pytest.mark.parametrize("out_activation", ["identity", "tanh"])
def test_backward_matches_finite_differences(sizes, activation, layer_norm, out_activation):
    rng = np.random.default_rng(zlib.crc32(f"{sizes}{activation}{layer_norm}{out_activation}".encode()))
    net = MLP(sizes, activation=activation, layer_norm=layer_norm, out_activation=out_activation)
    params = net.init(rng)
    for v in params.values():  # move gains/shifts/biases off their special init values
        v += 0.3 * rng.standard_normal(v.shape)
    x = rng.standard_normal((5, sizes[0]))
    w = rng.standard_normal((5, sizes[-1]))  # loss = Σ w·y, so dy = w

    def loss():
        return float(np.sum(net.forward(params, x)[0] * w))

    _, cache = net.forward(params, x)
    grads, dx = net.backward(params, cache, w)
    assert grads.keys() == params.keys()
    for key in params:
        assert rel_err(grads[key], numeric_grad(loss, params[key])) < 1e-6, key
    assert rel_err(dx, numeric_grad(loss, x)) < 1e-6


def test_output_layer_norm_gradients_match_finite_differences():
    rng = np.random.default_rng(11)
    net = MLP([3, 6, 5], activation="tanh", layer_norm=True, out_activation="tanh",
              out_layer_norm=True)
    params = net.init(rng)
    assert "gain1" in params and "shift1" in params  # the output layer is normalised too
    for v in params.values():
        v += 0.3 * rng.standard_normal(v.shape)
    x, w = rng.standard_normal((4, 3)), rng.standard_normal((4, 5))
    grads, dx = net.backward(params, net.forward(params, x)[1], w)
    loss = lambda: float(np.sum(net.forward(params, x)[0] * w))  # noqa: E731
    for key in params:
        assert rel_err(grads[key], numeric_grad(loss, params[key])) < 1e-6, key
    assert rel_err(dx, numeric_grad(loss, x)) < 1e-6
    for row in x:  # the acting path agrees with the batch path
        np.testing.assert_allclose(net.predict(params, row), net.forward(params, row[None])[0][0],
                                   rtol=1e-12, atol=1e-14)


def test_layer_norm_normalises_rows():
    net = MLP([3, 8, 1], activation="identity", layer_norm=True)
    params = net.init(np.random.default_rng(0))
    _, cache = net.forward(params, np.random.default_rng(1).standard_normal((4, 3)) * 5)
    h = cache[0].out  # identity activation: output is the normalised row
    np.testing.assert_allclose(h.mean(axis=1), 0, atol=1e-12)
    np.testing.assert_allclose(h.std(axis=1), 1, atol=1e-4)


def test_init_bounds_and_small_final_layer():
    net = MLP([10, 64, 4], out_init=3e-3)
    params = net.init(np.random.default_rng(0))
    assert all(v.dtype == np.float64 for v in params.values())
    assert np.abs(params["W0"]).max() <= np.sqrt(1 / 10)
    assert np.abs(params["W0"]).max() > 0.9 * np.sqrt(1 / 10)
    assert np.all(params["b0"] == 0)
    assert np.abs(params["W1"]).max() <= 3e-3
    np.testing.assert_array_equal(params["gain0"], 1)


def test_same_seed_same_params():
    net = MLP([2, 16, 3])
    a, b = net.init(np.random.default_rng(7)), net.init(np.random.default_rng(7))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_flatten_unflatten_round_trip():
    net = MLP([3, 6, 2])
    params = net.init(np.random.default_rng(0))
    vec = flatten(params)
    assert vec.shape == (sum(v.size for v in params.values()),)
    back = unflatten(vec, like=params)
    for k in params:
        np.testing.assert_array_equal(back[k], params[k])
    back["W0"][0, 0] += 1  # a copy, not a view of vec
    assert vec[0] == params["W0"][0, 0]
    views = unflatten(vec, like=params, copy=False)  # views: writes reach vec
    views["b1"] += 2.0
    np.testing.assert_array_equal(unflatten(vec, like=params)["b1"], params["b1"] + 2.0)
    with pytest.raises(TypeError, match="float NumPy array"):
        unflatten(vec.tolist(), like=params, copy=False)


@pytest.mark.parametrize("loss_fn", [huber, squared_error])
def test_regression_loss_gradients(loss_fn):
    rng = np.random.default_rng(3)
    pred, target = rng.standard_normal((6, 2)) * 2, rng.standard_normal((6, 2))
    _, d = loss_fn(pred, target)
    num = numeric_grad(lambda: float(loss_fn(pred, target)[0]), pred)
    assert rel_err(d, num) < 1e-6


def test_huber_values():
    loss, _ = huber(np.array([0.5, 3.0]), np.array([0.0, 0.0]))
    assert loss == pytest.approx((0.125 + 2.5) / 2)


def test_cross_entropy_gradient_and_value():
    rng = np.random.default_rng(4)
    logits, labels = rng.standard_normal((5, 3)), rng.integers(0, 3, 5)
    loss, d = softmax_cross_entropy(logits, labels)
    p = np.exp(logits) / np.exp(logits).sum(1, keepdims=True)
    assert loss == pytest.approx(-np.mean(np.log(p[np.arange(5), labels])))
    num = numeric_grad(lambda: float(softmax_cross_entropy(logits, labels)[0]), logits)
    assert rel_err(d, num) < 1e-6


def test_l2_penalty_gradient():
    params = MLP([3, 4, 2]).init(np.random.default_rng(0))
    loss, grads = l2_penalty(params, 0.01)
    assert set(grads) == {"W0", "W1"}
    num = numeric_grad(lambda: l2_penalty(params, 0.01)[0], params["W1"])
    assert rel_err(grads["W1"], num) < 1e-6


# --- bad input -----------------------------------------------------------------

def test_bad_sizes_and_activation():
    with pytest.raises(ValueError, match="sizes"):
        MLP([3])
    with pytest.raises(ValueError, match="sizes"):
        MLP([3, 0, 2])
    with pytest.raises(ValueError, match="activation"):
        MLP([3, 2], activation="sigmoid")
    with pytest.raises(ValueError, match="out_activation"):
        MLP([3, 2], out_activation="softplus")


def test_bad_x_and_dy():
    net = MLP([3, 4, 2])
    params = net.init(np.random.default_rng(0))
    with pytest.raises(ValueError, match="x must be"):
        net.forward(params, np.zeros((5, 4)))
    with pytest.raises(ValueError, match="x must be"):
        net.forward(params, np.zeros(3))
    _, cache = net.forward(params, np.zeros((5, 3)))
    with pytest.raises(ValueError, match="dy"):
        net.backward(params, cache, np.zeros((5, 3)))


def test_unflatten_wrong_length():
    params = MLP([3, 2]).init(np.random.default_rng(0))
    with pytest.raises(ValueError, match="vec"):
        unflatten(np.zeros(3), like=params)


def test_loss_shape_mismatch():
    with pytest.raises(ValueError, match="same shape"):
        huber(np.zeros((4, 1)), np.zeros(4))


def test_layer_norm_of_a_constant_row_stays_finite():
    # the ε inside the square root is what keeps a zero-variance row finite
    gain, shift = np.full(4, 2.0), np.arange(4.0)
    h, z_hat, inv_std = layer_norm(np.full((2, 4), 3.0), gain, shift)
    np.testing.assert_array_equal(h, np.tile(shift, (2, 1)))
    assert np.all(np.isfinite(inv_std)) and inv_std[0, 0] == pytest.approx(1 / np.sqrt(1e-5))
