"""ex01: z = x W + b, backward."""


def dense_backward(x, W, dz):
    return x.T @ dz, dz.sum(axis=0), dz @ W.T     # (n_in, B) @ (B, n_out), (n_out,), (B, n_in)


SOLUTION = (dense_backward,)

WRONG = {
    "dW transposed (dzᵀ x)": (lambda x, W, dz: (dz.T @ x, dz.sum(axis=0), dz @ W.T),),
    "db averaged over the batch, not summed": (lambda x, W, dz: (x.T @ dz, dz.mean(axis=0), dz @ W.T),),
    "db summed over the wrong axis": (lambda x, W, dz: (x.T @ dz, dz.sum(axis=1), dz @ W.T),),
    "dx without the transpose (dz W)": (lambda x, W, dz: (x.T @ dz, dz.sum(axis=0), dz @ W),),
    "sign flipped": (lambda x, W, dz: (-(x.T @ dz), -dz.sum(axis=0), -(dz @ W.T)),),
}
