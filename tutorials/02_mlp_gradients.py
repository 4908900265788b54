"""Tutorial 2 — the MLP: a gradient check, then a regression fitted with Adam.

Goal: trust the hand-written backpropagation before building RL on it. We
compare ``MLP.backward`` with central finite differences, then fit
y = sin(3x) with a tanh + layer-norm network and Adam.

Paper: the networks of [dB20] supplement (tanh, layer norm, Adam).
Runtime: ~3 s (``--fast``: ~1 s). Output to expect: relative errors around
1e-9 for every parameter, then a mean squared error falling below 0.01. The
script checks both (an error above 1e-6 means a backward rule is wrong).
"""


import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import numpy as np

from mini_drlcma.losses import squared_error
from mini_drlcma.mlp import MLP
from mini_drlcma.optim import Adam
from mini_drlcma.study.cli import Parser
from mini_drlcma.study.progress import stop_cleanly


def gradient_check():
    rng = np.random.default_rng(0)
    net = MLP([3, 8, 8, 2], activation="tanh", layer_norm=True)
    params = net.init(rng)
    x, target = rng.standard_normal((5, 3)), rng.standard_normal((5, 2))
    loss = lambda: squared_error(net.forward(params, x)[0], target)[0]  # noqa: E731
    y, cache = net.forward(params, x)
    grads, _ = net.backward(params, cache, squared_error(y, target)[1])
    print("parameter  max relative error (backprop vs central differences)")
    worst = 0.0
    for key, p in params.items():
        numeric = np.zeros_like(p)
        for i in np.ndindex(p.shape):
            old = p[i]
            p[i] = old + 1e-6
            up = loss()
            p[i] = old - 1e-6
            down = loss()
            p[i] = old
            numeric[i] = (up - down) / 2e-6
        err = np.max(np.abs(grads[key] - numeric) / np.maximum(1e-8, np.abs(grads[key]) + np.abs(numeric)))
        print(f"{key:<9}  {err:.2e}")
        assert err < 1e-6, f"the gradient of {key} disagrees with finite differences"
        worst = max(worst, err)
    return worst


def regression(steps):
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (256, 1))
    y = np.sin(3 * x)
    net = MLP([1, 32, 32, 1], activation="tanh", layer_norm=True)
    params = net.init(rng)
    opt = Adam(params, lr=3e-3)
    for step in range(steps + 1):
        out, cache = net.forward(params, x)
        loss, dy = squared_error(out, y)
        if step % (steps // 5) == 0:
            print(f"step {step:5d}  mean squared error {2 * loss:.5f}")
        grads, _ = net.backward(params, cache, dy)
        opt.step(params, grads)
    assert 2 * loss < 0.01, f"the fit did not converge: mean squared error {2 * loss:.4f}"
    return 2 * loss


def main(fast):
    worst = gradient_check()
    mse = regression(500 if fast else 3000)
    print(f"shown: backpropagation agrees with central differences (worst relative error "
          f"{worst:.1e}), and Adam fits sin(3x) to a mean squared error of {mse:.4f}")


if __name__ == "__main__":
    parser = Parser(description=__doc__)
    parser.add_argument("--fast", action="store_true",
                        help="500 Adam steps of the regression instead of 3000: seconds")
    fast = parser.parse_args().fast
    stop_cleanly(lambda: main(fast))
