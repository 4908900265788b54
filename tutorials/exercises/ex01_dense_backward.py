"""Exercise 1 — the backward pass of a dense layer.

Task: a dense layer computes z = x @ W + b for a batch x of shape (B, n_in).
Given dz = ∂loss/∂z of shape (B, n_out), return the gradients
(dW, db, dx) with shapes (n_in, n_out), (n_out,), (B, n_in).

Run ``python ex01_dense_backward.py`` to check your answer against
``mini_drlcma.mlp.MLP.backward`` on seeded random inputs.
"""

import numpy as np

from checking import assert_close, run_check


def dense_backward(x, W, dz):
    # ---- your code here: return dW, db, dx ----
    raise NotImplementedError


def check(fn=dense_backward) -> bool:
    from mini_drlcma.mlp import MLP

    def compare():
        rng = np.random.default_rng(0)
        for n_in, n_out, batch in ((3, 4, 5), (7, 2, 1), (5, 5, 8)):
            net = MLP([n_in, n_out], activation="identity", layer_norm=False)
            params = net.init(rng)
            params["b0"] = rng.standard_normal(n_out)
            x, dz = rng.standard_normal((batch, n_in)), rng.standard_normal((batch, n_out))
            _, cache = net.forward(params, x)
            grads, dx = net.backward(params, cache, dz)
            dW_s, db_s, dx_s = fn(x, params["W0"], dz)
            assert_close(dW_s, grads["W0"], "dW")
            assert_close(db_s, grads["b0"], "db")
            assert_close(dx_s, dx, "dx")
    return run_check("dense layer backward", compare)


if __name__ == "__main__":
    check()
